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

import copy
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

from football_env import constants, validation
from football_env.events import ContactTracker
from football_env.observations import ARENA_FRAMES, ObservationBuilder
from football_env.rewards import RewardChannels
from football_env.scene import PitchGeometry, Scene, half_size_from_area

#: Distance (m) from a goal mouth beyond which the ball cannot reach a goal within one
#: 30 ms control step (it would need more than 150 m/s): no per-substep goal check then.
GOAL_RANGE = 5.0

def finite_or_zero(value: np.ndarray) -> np.ndarray:
    """``value`` with NaN and infinities replaced by 0 (observations after a blow-up)."""
    return np.nan_to_num(value, nan=0.0, posinf=0.0, neginf=0.0)


#: A spawner places the ball and players for a kick-off: ``spawner(game, rng)``.
Spawner = Callable[["FootballGame", np.random.Generator], None]
#: Keys of ``reset(options=...)`` placement (contract 6 of the suite).
PLACEMENT_KEYS = ("ball_pos", "player_pos", "player_yaw")


def check_placement(options: dict | None, num_players: int) -> dict[str, np.ndarray]:
    """Validates ``reset(options=...)``: any subset of ``PLACEMENT_KEYS`` (other keys are
    ignored with a warning), finite values,
    ``ball_pos`` (x, y) or (x, y, z) with z at most ``validation.MAX_BALL_HEIGHT``,
    ``player_pos`` (n, 2), ``player_yaw`` (n,) within +-``validation.MAX_YAW``, metres /
    radians in world coordinates (home attacks +x). Returns them as float arrays. Whether
    the positions lie inside the pitch is checked by ``check_inside`` once the pitch is
    known."""
    if options is None:
        return {}
    if not isinstance(options, dict):
        raise TypeError(f"options must be a dict with keys among {PLACEMENT_KEYS}, "
                        f"got {type(options).__name__}")
    unknown = sorted(set(options) - set(PLACEMENT_KEYS), key=str)
    if unknown:  # ignored as Gymnasium envs do (API checkers pass made-up options), said
        warnings.warn(f"reset options {unknown} ignored; placement keys are "
                      f"{list(PLACEMENT_KEYS)}", stacklevel=4)
    shapes = {"ball_pos": ((2,), (3,)), "player_pos": ((num_players, 2),),
              "player_yaw": ((num_players,),)}
    out = {}
    for key, value in options.items():
        if value is None or key not in shapes:
            continue
        array = np.asarray(value)
        if array.dtype.kind not in "iuf" or array.shape not in shapes[key]:
            wanted = " or ".join(str(s) for s in shapes[key])
            raise ValueError(f"options[{key!r}] must be real numbers of shape {wanted}, got "
                             f"{value!r}")
        array = array.astype(np.float64)
        if not np.isfinite(array).all():
            raise ValueError(f"options[{key!r}] must be finite, got {value!r}")
        out[key] = array
    ball = out.get("ball_pos")
    if ball is not None and len(ball) == 3 and ball[2] > validation.MAX_BALL_HEIGHT:
        raise ValueError(f"options['ball_pos'] height must be at most "
                         f"{validation.MAX_BALL_HEIGHT} m (the hoardings), got {ball[2]!r}")
    yaw = out.get("player_yaw")
    if yaw is not None and (np.abs(yaw) > validation.MAX_YAW).any():
        raise ValueError(f"options['player_yaw'] must be radians in [-2 pi, 2 pi], got "
                         f"{options['player_yaw']!r}")
    return out


def check_inside(pitch: PitchGeometry, ball_pos: np.ndarray | None = None,
                 player_pos: np.ndarray | None = None, **_: Any) -> None:
    """Raises ``ValueError`` unless ``ball_pos`` lies inside the field and ``player_pos``
    inside the arena of ``pitch`` (a placement checked by ``check_placement``)."""
    if ball_pos is not None:
        inside = np.array([pitch.field_half_length, pitch.field_half_width]
                          ) - constants.BALL_RADIUS
        if (np.abs(ball_pos[:2]) >= inside).any():
            raise ValueError(f"ball_pos {ball_pos.tolist()} must be inside the field "
                             f"(|x| < {inside[0]:.2f}, |y| < {inside[1]:.2f} m)")
    if player_pos is not None:
        inside = np.array([pitch.half_length, pitch.half_width])
        if (np.abs(player_pos) >= inside).any():
            raise ValueError(f"player_pos must be inside the arena (|x| < {inside[0]:.2f}, "
                             f"|y| < {inside[1]:.2f} m), got {player_pos.tolist()}")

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
    channels: dict[str, np.ndarray]  # rewards.CHANNELS; "match_result" set on the last step
    touch: np.ndarray
    fallen: np.ndarray
    unstable: bool
    terminated: bool
    truncated: bool

    @property
    def restarts_play(self) -> bool:
        """A goal that did not end the episode: play restarts from a kick-off."""
        return bool(self.goal) and not (self.terminated or self.truncated)


class FootballGame:
    """One football match simulation.

    Args:
      team_size: players per team (1 to 11).
      walker: "humanoid" (56-DoF CMU humanoid) or "boxhead" (dm_control BoxHead).
      walker_version: "2019" (default: dm_control soccer's CMU humanoid, the paper's body)
        or "2020" (V2020 gains, force limits and actuator filter).
      time_limit: episode length in seconds (truncation).
      terminate_on_goal: end the episode at the first goal instead of restarting play.
      physics_timestep, control_timestep: seconds (control must be a multiple).
      pitch_half_size: fixed arena half extents ``(length, width)``; ``None`` samples per episode.
      spawner: kick-off placement (default ``uniform_spawn``).
      arena_frame: frame of the 2-d arena observations ("heading" or "dm_control",
        see ``ObservationBuilder``).
      scene: a compiled scene to play on instead of compiling one (``Scene.replica`` of
        a game built with the same ``team_size``, walker and timesteps; ``replica``).
      others_end_effectors: add the other players' own-frame end effectors to their rows
        (``ObservationBuilder``).
    """

    def __init__(
        self,
        team_size: int = 2,
        walker: str = "humanoid",
        walker_version: str = "2019",
        time_limit: float = constants.TRAINING_TIME_LIMIT,
        terminate_on_goal: bool = False,
        physics_timestep: float = constants.PHYSICS_TIMESTEP,
        control_timestep: float = constants.CONTROL_TIMESTEP,
        pitch_half_size: tuple[float, float] | None = None,
        spawner: Spawner = uniform_spawn,
        arena_frame: str = "heading",
        scene: Scene | None = None,
        others_end_effectors: bool = False,
    ):
        team_size = validation.check_int("team_size", team_size, 1, 11)
        validation.check_bool("others_end_effectors", others_end_effectors)
        physics_timestep, control_timestep = validation.check_timesteps(physics_timestep,
                                                                        control_timestep)
        time_limit = validation.check_time_limit(time_limit, control_timestep)
        self.terminate_on_goal = validation.check_bool("terminate_on_goal", terminate_on_goal)
        self.pitch_half_size = validation.check_pitch_half_size(pitch_half_size)
        self.spawner = validation.check_callable("spawner", spawner, "spawner(game, rng)")
        validation.check_choice("arena_frame", arena_frame, ARENA_FRAMES)
        self.team_size = team_size
        self._config = dict(team_size=team_size, walker=walker, walker_version=walker_version,
                            time_limit=time_limit, terminate_on_goal=terminate_on_goal,
                            physics_timestep=physics_timestep,
                            control_timestep=control_timestep,
                            pitch_half_size=pitch_half_size, spawner=spawner,
                            arena_frame=arena_frame,
                            others_end_effectors=others_end_effectors)
        if scene is None:
            scene = Scene(team_size, team_size, walker, walker_version, physics_timestep,
                          control_timestep)
        elif (scene.num_home, scene.num_away, scene.walker_kind, scene.walker_version,
              scene.physics_timestep, scene.control_timestep) != (
                  team_size, team_size, walker, walker_version, physics_timestep,
                  control_timestep):
            raise ValueError("scene was compiled for another team size, walker or timestep")
        self.scene = scene
        self.time_limit = time_limit
        self.max_steps = int(round(time_limit / control_timestep))
        self.contacts = ContactTracker(self.scene)
        self.observations = ObservationBuilder(self.scene, arena_frame=arena_frame,
                                               others_end_effectors=others_end_effectors)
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

    def check_reset(self, rng: np.random.Generator, placement: dict | None = None
                    ) -> dict[str, np.ndarray]:
        """``placement`` checked (``check_placement``, then ``check_inside`` the pitch that
        ``reset(rng, ...)`` would sample, drawn from a copy of ``rng``), changing nothing."""
        placement = check_placement(placement, self.scene.num_players)
        if placement:
            check_inside(PitchGeometry(*self.sample_pitch(copy.deepcopy(rng))), **placement)
        return placement

    def reset(self, rng: np.random.Generator, placement: dict | None = None) -> None:
        """New episode: pitch sampled, kick-off by the spawner, then ``placement``
        (``check_placement``) overriding what the spawner sampled. A placement that is
        rejected is rejected before anything changes (``check_reset``)."""
        placement = self.check_reset(rng, placement)
        self.rng = rng
        s = self.scene
        mujoco.mj_resetData(s.model, s.data)
        s.set_pitch(*self.sample_pitch(rng))
        self.step_count = 0
        self.unstable = False
        self.goals[:] = 0
        self.contacts.begin_step()
        self.kick_off()
        if placement:
            self.place(**placement)

    def place(self, ball_pos: np.ndarray | None = None, player_pos: np.ndarray | None = None,
              player_yaw: np.ndarray | None = None) -> None:
        """Moves the ball (at rest) and players (upright, at rest) of the current kick-off.

        ``ball_pos`` (2,) or (3,): the ball centre, as ``match_state()["ball_pos"]`` (a
        height below resting on the ground is raised to it); an omitted height keeps the
        spawner's. ``player_pos``
        (n, 2) and ``player_yaw`` (n,): an omitted one keeps the spawner's. Positions must
        lie inside the current arena (ball: inside the field); overlaps are not checked.
        """
        s = self.scene
        check_inside(s.pitch, ball_pos, player_pos)
        if ball_pos is not None:
            centre = np.append(ball_pos[:2], ball_pos[2] if len(ball_pos) == 3
                               else s.ball_pos()[2])
            # the ball body's origin is its bottom, one radius below the centre
            s.place_ball((centre[0], centre[1], max(0.0, centre[2] - constants.BALL_RADIUS)))
        if player_pos is not None or player_yaw is not None:
            xy = s.player_pos()[:, :2].copy() if player_pos is None else player_pos
            yaws = (np.array([s.walker_yaw(i) for i in range(s.num_players)])
                    if player_yaw is None else player_yaw)
            for i in range(s.num_players):
                s.place_walker(i, float(xy[i, 0]), float(xy[i, 1]), float(yaws[i]))
        mujoco.mj_forward(s.model, s.data)
        self.contacts.begin_step()
        self.contacts.reset()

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
        goal, unstable = self.simulate(actions)
        final = self.goals if self.ends(goal, unstable) else None
        return self.conclude(goal, unstable, self.rewards.compute(goal, self.last_touch, final))

    def simulate(self, actions: np.ndarray, ball_near: bool | None = None,
                 near_goal: bool | None = None, finish_contacts: bool = True
                 ) -> tuple[int, bool]:
        """The physics of one control step (``step`` without rewards and kick-off): updates
        touches, the last toucher and the score; returns (goal flag, physics blew up).

        ``ball_near`` (some player within ``events.TOUCH_RANGE`` of the ball) and
        ``near_goal`` (the ball within ``GOAL_RANGE`` of a goal) describe the state before
        the step when the caller has them for many matches at once (None: read here);
        ``finish_contacts=False`` leaves the fallen flags to ``events.end_steps``."""
        s, d = self.scene, self.scene.data
        d.ctrl[s.actuator_ids] = actions
        self.observations.prev_action[:] = actions
        goal = 0

        def first_goal() -> None:  # the first substep with the ball in a goal counts
            nonlocal goal
            if not goal:
                goal = s.goal_scored()

        near = s.ball_near_goal(GOAL_RANGE) if near_goal is None else near_goal
        unstable = self.unstable = self.contacts.step_physics(
            first_goal if near else None, ball_near, finish_contacts)
        self.step_count += 1
        if self.contacts.touch.any():
            touched = np.flatnonzero(self.contacts.touch)
            # Several touchers in one step: keep the current possessor if among them,
            # else the lowest index (dm_control records the first contact it finds).
            if self.last_touch not in touched:
                self.last_touch = int(touched[0])
        if goal:
            self.goals[0 if goal > 0 else 1] += 1
        return goal, unstable

    def _end_flags(self, goal: int, unstable: bool) -> tuple[bool, bool]:
        """(terminated, truncated) of the step just simulated."""
        return (bool(goal and self.terminate_on_goal),
                bool(unstable or self.step_count >= self.max_steps))

    def ends(self, goal: int, unstable: bool) -> bool:
        """Whether the step just simulated ends the episode."""
        return any(self._end_flags(goal, unstable))

    def conclude(self, goal: int, unstable: bool, channels: dict[str, np.ndarray]
                 ) -> StepOutcome:
        """The outcome of the step just simulated, given its reward ``channels``
        (``rewards.compute``); restarts play after a goal that does not end the episode."""
        terminated, truncated = self._end_flags(goal, unstable)
        outcome = StepOutcome(
            goal=goal, scorer=self.last_touch if goal else -1, channels=channels,
            touch=self.contacts.touch.copy(), fallen=self.contacts.fallen.copy(),
            unstable=bool(unstable), terminated=terminated, truncated=truncated,
        )
        if outcome.restarts_play:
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
        return self.observations.views(self.observe_flat())

    def observe_flat(self) -> np.ndarray:
        """``observe`` as one (n, ``observations.size``) array, ``observations.keys`` in order."""
        flat = self.observations.build_flat()
        return finite_or_zero(flat) if self.unstable else flat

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
