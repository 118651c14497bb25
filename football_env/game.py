"""The rules of the game on top of the scene: kick-off, goals, restarts, time.

Paper, Section 2 "Environment Dynamics": players and ball start uniformly in a
central region with random headings; a ball through a goal scores for the
other team, after which everything restarts with the same initialization and
play continues (unless ``terminate_on_goal``); the ball bounces off the touch
and goal lines (the ball-only field box), players may cross them up to the
hoardings. The pitch size is sampled per episode so that the area per player is
uniform in [100, 350] m^2 at dm_control's 4:3 aspect ratio (both extents stay
inside dm_control's MINI_FOOTBALL ranges).

This class is the engine shared by the PettingZoo and Gymnasium APIs; its
methods work on arrays indexed by player (home players first).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import mujoco
import numpy as np

from football_env import constants
from football_env.events import ContactTracker
from football_env.observations import ObservationBuilder
from football_env.rewards import RewardChannels
from football_env.scene import PitchGeometry, Scene, half_size_from_area

#: Distance (m) from a goal mouth beyond which the ball cannot reach a goal within one
#: 30 ms control step (it would need more than 150 m/s): no per-substep goal check then.
GOAL_RANGE = 5.0

#: A spawner places the ball and players for a kick-off: ``spawner(game, rng)``.
Spawner = Callable[["FootballGame", np.random.Generator], None]

def uniform_spawn(game: FootballGame, rng: np.random.Generator) -> None:
    """dm_control's ``UniformInitializer``: ball and players uniform in the central
    ``SPAWN_RATIO`` of the arena, random headings, retried until no two entities touch."""
    scene = game.scene
    spawn = np.array([scene.pitch.half_length, scene.pitch.half_width]) * constants.SPAWN_RATIO
    for _ in range(constants.MAX_SPAWN_RETRIES + 1):
        x, y = rng.uniform(-spawn, spawn)
        scene.place_ball((x, y, constants.INIT_BALL_Z))
        for i in range(scene.num_players):
            x, y = rng.uniform(-spawn, spawn)
            scene.place_walker(i, x, y, rng.uniform(-np.pi, np.pi))
        mujoco.mj_forward(scene.model, scene.data)
        if not scene.entities_overlap():
            return
    raise RuntimeError(
        f"uniform_spawn: no overlap-free kick-off in {constants.MAX_SPAWN_RETRIES} tries"
    )


@dataclass
class StepOutcome:
    """What one control step produced (arrays indexed by player)."""

    goal: int  # +1 home scored, -1 away scored, 0 none
    scorer: int  # last toucher before the goal, -1 if none or no goal
    channels: dict[str, np.ndarray]
    touch: np.ndarray
    fallen: np.ndarray
    unstable: bool
    terminated: bool
    truncated: bool


class FootballGame:
    """One football match simulation.

    Args:
      team_size: players per team (1 to 11).
      walker: "humanoid" (56-DoF CMU humanoid) or "boxhead" (dm_control BoxHead).
      walker_version: "2020" (V2020 gains and force limits) or "2019".
      time_limit: episode length in seconds (truncation).
      terminate_on_goal: end the episode at the first goal instead of restarting play.
      physics_timestep, control_timestep: seconds (control must be a multiple).
      pitch_half_size: fixed arena half extents ``(length, width)``; ``None`` samples per episode.
      spawner: kick-off placement (default ``uniform_spawn``).
      arena_frame: frame of the 2-d arena observations ("heading" or "dm_control",
        see ``ObservationBuilder``).
      scene: a compiled scene to play on instead of compiling one (``Scene.replica`` of
        a game built with the same ``team_size``, walker and timesteps; ``replica``).
    """

    def __init__(
        self,
        team_size: int = 2,
        walker: str = "humanoid",
        walker_version: str = "2020",
        time_limit: float = constants.TRAINING_TIME_LIMIT,
        terminate_on_goal: bool = False,
        physics_timestep: float = constants.PHYSICS_TIMESTEP,
        control_timestep: float = constants.CONTROL_TIMESTEP,
        pitch_half_size: tuple[float, float] | None = None,
        spawner: Spawner = uniform_spawn,
        arena_frame: str = "heading",
        scene: Scene | None = None,
    ):
        if not isinstance(team_size, (int, np.integer)) or not 1 <= team_size <= 11:
            raise ValueError(f"team_size must be an integer in [1, 11], got {team_size!r}")
        if not time_limit > 0:
            raise ValueError(f"time_limit must be positive seconds, got {time_limit!r}")
        self.team_size = int(team_size)
        self._config = dict(team_size=team_size, walker=walker, walker_version=walker_version,
                            time_limit=time_limit, terminate_on_goal=terminate_on_goal,
                            physics_timestep=physics_timestep,
                            control_timestep=control_timestep,
                            pitch_half_size=pitch_half_size, spawner=spawner,
                            arena_frame=arena_frame)
        if scene is None:
            scene = Scene(team_size, team_size, walker, walker_version, physics_timestep,
                          control_timestep)
        elif (scene.num_home, scene.num_away, scene.walker_kind, scene.walker_version,
              scene.physics_timestep, scene.control_timestep) != (
                  team_size, team_size, walker, walker_version, physics_timestep,
                  control_timestep):
            raise ValueError("scene was compiled for another team size, walker or timestep")
        self.scene = scene
        self.time_limit = float(time_limit)
        self.max_steps = int(round(time_limit / control_timestep))
        self.terminate_on_goal = terminate_on_goal
        self.pitch_half_size = pitch_half_size
        self.spawner = spawner
        self.contacts = ContactTracker(self.scene)
        self.observations = ObservationBuilder(self.scene, arena_frame=arena_frame)
        self.rewards = RewardChannels(self.scene)
        self.step_count = 0
        self.unstable = False  # the last step blew up
        self.last_touch = -1
        self.last_goal = 0
        self.goals = np.zeros(2, dtype=np.int64)
        self.rng = np.random.default_rng()

    def replica(self, share_model: bool = False) -> FootballGame:
        """A new, independent match with this one's settings on ``scene.replica(share_model)``
        (no recompilation); its trajectories equal those of a game compiled on its own."""
        return FootballGame(**self._config, scene=self.scene.replica(share_model))

    # ------------------------------------------------------------------ reset
    def sample_pitch(self, rng: np.random.Generator) -> tuple[float, float]:
        """Arena half extents for an area per player uniform in [100, 350] m^2."""
        if self.pitch_half_size is not None:
            return self.pitch_half_size
        area = rng.uniform(constants.MIN_AREA_PER_PLAYER, constants.MAX_AREA_PER_PLAYER)
        return half_size_from_area(area * self.scene.num_players)

    def reset(self, rng: np.random.Generator) -> None:
        self.rng = rng
        s = self.scene
        mujoco.mj_resetData(s.model, s.data)
        s.set_pitch(*self.sample_pitch(rng))
        self.step_count = 0
        self.unstable = False
        self.goals[:] = 0
        self.contacts.begin_step()
        self.kick_off()

    def kick_off(self) -> None:
        """Places everything with the spawner and forgets who touched the ball last."""
        s = self.scene
        s.activate()
        self.spawner(self, self.rng)
        mujoco.mj_forward(s.model, s.data)
        self.contacts.reset()
        self.observations.prev_action[:] = 0.0
        self.last_touch = -1
        self.last_goal = 0

    # ------------------------------------------------------------------- step
    def step(self, actions: np.ndarray) -> StepOutcome:
        """Advances one control step with ``actions`` (n, num_actuators), validated and
        clipped by ``validation.check_action``."""
        s, d = self.scene, self.scene.data
        d.ctrl[s.actuator_ids] = actions
        self.observations.prev_action[:] = actions
        goal = 0

        def first_goal() -> None:  # the first substep with the ball in a goal counts
            nonlocal goal
            if not goal:
                goal = s.goal_scored()

        near = s.ball_near_goal(GOAL_RANGE)
        unstable = self.unstable = self.contacts.step_physics(first_goal if near else None)
        self.step_count += 1
        touched = np.flatnonzero(self.contacts.touch)
        if touched.size:
            # Several touchers in one step: keep the current possessor if among them,
            # else the lowest index (dm_control records the first contact it finds).
            if self.last_touch not in touched:
                self.last_touch = int(touched[0])
        scorer = self.last_touch if goal else -1
        channels = self.rewards.compute(goal, self.last_touch)
        outcome = StepOutcome(
            goal=goal, scorer=scorer, channels=channels, touch=self.contacts.touch.copy(),
            fallen=self.contacts.fallen.copy(), unstable=bool(unstable),
            terminated=bool(goal and self.terminate_on_goal),
            truncated=bool(unstable or self.step_count >= self.max_steps),
        )
        if goal:
            self.goals[0 if goal > 0 else 1] += 1
        if goal and not outcome.terminated and not outcome.truncated:
            self.kick_off()
        self.last_goal = goal
        return outcome

    # ------------------------------------------------------------- accessors
    @property
    def time(self) -> float:
        return self.step_count * self.scene.control_timestep

    @property
    def pitch(self) -> PitchGeometry:
        return self.scene.pitch

    def observe(self) -> dict[str, np.ndarray]:
        """All players' observations; after a blow-up, non-finite values become 0."""
        obs = self.observations.build()
        if self.unstable:
            for value in obs.values():
                np.nan_to_num(value, copy=False, nan=0.0, posinf=0.0, neginf=0.0)
        return obs

    def match_state(self) -> dict[str, np.ndarray | float | int]:
        """Ball and player state of the current step (see ``docs/observations.md``)."""
        s, d = self.scene, self.scene.data
        return {
            "time": self.time,
            "ball_pos": s.ball_pos().copy(),
            "ball_vel": s.ball_vel().copy(),
            "player_pos": s.player_pos().copy(),
            "player_vel": s.player_vel().copy(),
            "player_quat": s.player_quat().copy(),
            "fallen": self.contacts.fallen.copy(),
            "touch": self.contacts.touch.copy(),
            "last_touch": self.last_touch,
            "goal": self.last_goal,
            "qpos": d.qpos.copy(),
            "qvel": d.qvel.copy(),
        }
