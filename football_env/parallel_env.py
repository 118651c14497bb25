"""PettingZoo ``ParallelEnv`` for humanoid football.

Agents are ``home_0 .. home_{k-1}, away_0 .. away_{k-1}``. Each acts with 56
desired joint positions in [-1, 1] every 30 ms (Section 2 "Observation and
Actuation"); actions outside the bounds are clipped; NaN/inf, wrongly shaped,
complex, string, masked or bfloat16 actions raise ``ValueError`` before anything
moves (``validation.check_action``).

``infos[agent]`` has the same keys with the same types at ``reset()`` and at every
``step()`` (reset values in brackets), so vectorising libraries can build their info
arrays from any step:

==================== ============================ ===========================================
key                  type                         meaning
==================== ============================ ===========================================
``score``            ndarray int64 (2,) [0, 0]    goals (home, away) so far
``physics_unstable`` bool [False]                 MuJoCo reported an instability this step;
                                                  the episode is truncated for all
``touched_ball``     bool [False]                 this agent touched the ball this step
``fallen``           bool [False]                 this agent is fallen (paper's definition)
``touches``          ndarray bool (n,) [False]    who touched the ball this step,
                                                  ``possible_agents`` order
``possession``       int [-1]                     team of the last toucher since kick-off:
                                                  -1 none, 0 home, 1 away
``goal_team``        int [-1]                     -1 no goal this step, 0 home scored,
                                                  1 away scored
``goal_scorer``      int [-1]                     index in ``possible_agents`` of the last
                                                  toucher before the goal, -1 none
``match_result``     int [0]                      0 until the episode's last step; then
                                                  +1 / -1 / 0: this agent's team wins /
                                                  loses / draws on the score at that moment
``reward_<name>``    float [0.0]                  one key per channel of ``rewards.CHANNELS``
                                                  (``rewards.channel_key(name)``), in that
                                                  order; ``rewards.channels_in(info)``
                                                  gives them back as {name: float}
==================== ============================ ===========================================

Team codes are 0 = home, 1 = away everywhere. ``score`` and ``touches`` are read-only
arrays, new at every reset and step, shared by the agents of that step. The episode's
last step is the one whose termination or truncation is True: a time-limit truncation, a goal with
``terminate_on_goal`` (the scorers win) or a physics blow-up (``physics_unstable``; the
result is still the score at that moment: drop such episodes if you want only clean
ones). The env reward stays the game reward (+1 your team scores, -1 it concedes);
``match_result`` is also the ``match_result`` reward channel, as a float in
``reward_match_result`` (paper, "Learning Framework", "General Training Setup": in the
football task players receive +1 / -1 on the terminal state when their team wins /
loses, 0 for a tie). The same table is in
``docs/observations.md``.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from football_env import constants, validation
from football_env.game import PLACEMENT_KEYS, FootballGame, uniform_spawn
from football_env.render import MatchRenderer
from football_env.rewards import CHANNEL_KEYS, CHANNELS
from football_env.validation import check_action, check_actions

#: ``FootballGame`` goal flag (+1 home scored, -1 away, 0 none) -> info ``goal_team``.
_GOAL_TEAM = {0: -1, 1: 0, -1: 1}


def _frozen(array: np.ndarray) -> np.ndarray:
    array.flags.writeable = False
    return array


def agent_names(team_size: int) -> list[str]:
    return [f"home_{i}" for i in range(team_size)] + [f"away_{i}" for i in range(team_size)]


class FootballParallelEnv(ParallelEnv):
    """Humanoid football, all players acting simultaneously.

    Args:
      team_size: players per team, 1 to 11 (default 2).
      walker: "humanoid" (default) or "boxhead" (the paper's simple embodiment).
      walker_version: "2019" (default: dm_control soccer's CMU humanoid, the paper's
        1.5 m body) or "2020" (MoCapAct / CoMic's rescaled V2020 model: V2020 gains and
        force limits, an actuator filter observed as ``actuator_activation``). Humanoid
        only: with ``walker="boxhead"`` any other value than the default is an error.
      time_limit: seconds per episode (default 45 as in training; 90 to evaluate), at
        least one control step.
      terminate_on_goal: end the episode at the first goal (default: play continues).
      physics_timestep: seconds (default 0.005). control_timestep: seconds (default 0.03).
      flatten_observations: observations as one float32 ``Box`` per agent instead
        of a ``Dict`` (keys concatenated in ``observation_keys`` order).
      pitch_half_size: fixed arena half extents (length, width) in metres, with
        4.05 <= width <= length <= 50.67 (``validation.pitch_limits``: a field at least
        2 m around the goal mouth, longer than wide, at most the largest arena the
        default samples: 11 v 11 at 350 m^2 per player); default samples a new size per
        episode (100-350 m^2 per player at 4:3).
      spawner: kick-off placement ``spawner(game, rng)`` (default uniform, dm_control's).
      arena_frame: "heading" (default; goal and field corners as (forward, left) in
        the player's heading frame, exactly determined as the paper says) or
        "dm_control" (dm_control's projection ``xy @ xmat[:2, :2]``).
      others_end_effectors: widen each ``teammates`` / ``opponents`` row from 27 to 39
        columns with the other player's hands and feet in its own root frame, as
        dm_control's ``{prefix}_end_effectors_pos`` (default off; docs/observations.md).
      render_mode: None, "rgb_array" or "human".
      render_width, render_height: frame size in pixels (default None: 960 x 540, or
        640 x 360 on a software rasteriser such as OSMesa or llvmpipe); the broadcast
        camera frames the whole arena, both goals included.

    Every keyword is validated here, the error naming it and its accepted range.
    ``reset(seed, options)`` accepts a placement (``options``, see ``reset``).
    """

    metadata = {
        "name": "humanoid_football_v0",
        "render_modes": ["human", "rgb_array"],
        "render_fps": int(round(1.0 / constants.CONTROL_TIMESTEP)),
        "is_parallelizable": True,
    }

    def __init__(
        self,
        team_size: int = 2,
        walker: str = "humanoid",
        walker_version: str = "2019",
        time_limit: float = constants.TRAINING_TIME_LIMIT,
        terminate_on_goal: bool = False,
        physics_timestep: float = constants.PHYSICS_TIMESTEP,
        control_timestep: float = constants.CONTROL_TIMESTEP,
        flatten_observations: bool = False,
        pitch_half_size: tuple[float, float] | None = None,
        spawner=uniform_spawn,
        arena_frame: str = "heading",
        others_end_effectors: bool = False,
        render_mode: str | None = None,
        render_width: int | None = None,
        render_height: int | None = None,
    ):
        self._kwargs = {k: v for k, v in locals().items() if k != "self"}
        validation.check_bool("flatten_observations", flatten_observations)
        validation.check_render(render_mode, self.metadata["render_modes"], render_width,
                                render_height)
        view_keys = ("flatten_observations", "render_mode", "render_width", "render_height")
        self.game = FootballGame(**{k: v for k, v in self._kwargs.items() if k not in view_keys})
        self.metadata = dict(self.metadata, render_fps=int(round(1.0 / control_timestep)))
        self.possible_agents = agent_names(team_size)
        self.agents: list[str] = []
        self.render_mode = render_mode
        self._renderer = (MatchRenderer(self.game.scene.model, render_mode, render_width,
                                        render_height) if render_mode is not None else None)
        self.flatten_observations = flatten_observations
        # drawn at the first unseeded reset (Gymnasium's convention), so copies made by
        # pickling an env that was never reset (SuperSuit's concat_vec_envs) differ
        self._rng: np.random.Generator | None = None
        self._dict_space = self.game.observations.space()
        self.observation_keys: tuple[str, ...] = tuple(self._dict_space.spaces)
        self._num_actuators = self.game.scene.num_actuators
        if flatten_observations:
            # the builder's columns in ``observation_keys`` order (the flat Box's layout)
            slices = self.game.observations.slices
            self._flat_columns = np.concatenate([np.arange(*slices[k][:2])
                                                 for k in self.observation_keys])
            boxes = [self._dict_space[k] for k in self.observation_keys]
            low = np.concatenate([b.low.ravel() for b in boxes])
            high = np.concatenate([b.high.ravel() for b in boxes])
            self._agent_obs_space = spaces.Box(low, high, dtype=np.float32)
        else:
            self._agent_obs_space = self._dict_space
        self._agent_action_space = spaces.Box(-1.0, 1.0, (self._num_actuators,), np.float32)
        state_size = len(self._state_vector())
        self.state_space = spaces.Box(-np.inf, np.inf, (state_size,), np.float32)
        self._has_reset = False

    # ----------------------------------------------------------------- spaces
    # The same space object on every call, as PettingZoo advises, without
    # ``functools.cache`` (whose cache would keep every env ever built alive).
    def observation_space(self, agent: str) -> spaces.Space:
        self._check_agent(agent)
        return self._agent_obs_space

    def action_space(self, agent: str) -> spaces.Box:
        self._check_agent(agent)
        return self._agent_action_space

    def _check_agent(self, agent: str) -> None:
        if agent not in self.possible_agents:
            raise ValueError(f"unknown agent {agent!r}; agents are {self.possible_agents}")

    # ------------------------------------------------------------------- API
    def reset(self, seed: int | None = None, options: dict | None = None):
        """Starts an episode. ``options`` places the kick-off (any subset; given entries
        replace what the spawner sampled; world metres / radians, home attacks +x):

        * ``ball_pos``: (x, y) or (x, y, z) of the ball centre (as ``match_state()``), at
          rest, inside the field, at most ``validation.MAX_BALL_HEIGHT`` (10 m) high;
        * ``player_pos``: (n, 2) root positions in ``possible_agents`` order, upright and
          at rest, inside the arena (overlaps are not checked);
        * ``player_yaw``: (n,) headings (0 faces +x) in [-2 pi, 2 pi].

        ``seed``: None or a non-negative integer. A rejected seed or placement raises before
        anything changes: the env goes on as if the call had not been made. Restarts after
        goals use the spawner again.
        """
        if options is not None and not isinstance(options, Mapping):
            raise TypeError(f"options must be a dict with keys among {list(PLACEMENT_KEYS)} "
                            f"or None, got {type(options).__name__}")
        seed = validation.check_seed(seed)
        rng = np.random.default_rng(seed) if seed is not None or self._rng is None else self._rng
        self.game.reset(rng, dict(options) if options else None)  # checks before it changes
        self._rng = rng
        self.agents = list(self.possible_agents)
        self._has_reset = True
        common = {  # new objects on every reset: callers keep what they were given
            "score": _frozen(np.zeros(2, dtype=np.int64)), "physics_unstable": False,
            "touched_ball": False, "fallen": False,
            "touches": _frozen(np.zeros(len(self.agents), dtype=bool)), "possession": -1,
            "goal_team": -1, "goal_scorer": -1, "match_result": 0,
        }
        infos = {a: {**common, **dict.fromkeys(CHANNEL_KEYS, 0.0)} for a in self.agents}
        return self._observations(), infos

    def step(self, actions: dict[str, Any]):
        if not self.agents:
            if not self._has_reset:
                raise RuntimeError("step() called before reset(); call reset() first")
            raise RuntimeError("step() called after the episode ended; call reset() first")
        if not isinstance(actions, Mapping):
            raise TypeError(f"actions must be a dict {{agent: action}} for agents "
                            f"{self.agents}, got {type(actions).__name__}")
        unknown = set(actions) - set(self.possible_agents)
        if unknown:
            raise ValueError(f"actions for unknown agents {sorted(unknown)}; "
                             f"agents are {self.possible_agents}")
        missing = [a for a in self.agents if a not in actions]
        if missing:
            raise ValueError(f"missing actions for agents {missing}")
        joint = self._joint_action([actions[a] for a in self.agents])
        outcome = self.game.step(joint)
        channels = outcome.channels
        game_reward = (channels["scoring"] + channels["conceding"]).tolist()
        agents = self.agents
        rewards = dict(zip(agents, game_reward))
        terminations = dict.fromkeys(agents, outcome.terminated)
        truncations = dict.fromkeys(agents, outcome.truncated)
        # after a goal the kick-off has cleared the last touch: report the scorer's team
        possessor = outcome.scorer if outcome.goal else self.game.last_touch
        common = {
            "score": _frozen(self.game.goals.copy()),
            "physics_unstable": outcome.unstable,
            "touches": _frozen(outcome.touch),
            "possession": -1 if possessor < 0 else int(self.game.scene.player_team[possessor]),
            "goal_team": _GOAL_TEAM[outcome.goal],
            "goal_scorer": int(outcome.scorer),
        }
        per_agent = np.stack([channels[k] for k in CHANNELS], axis=1).tolist()
        touched, fallen = outcome.touch.tolist(), outcome.fallen.tolist()
        results = channels["match_result"].astype(np.int64).tolist()
        infos = {a: {**common, "touched_ball": touched[i], "fallen": fallen[i],
                     "match_result": results[i], **dict(zip(CHANNEL_KEYS, per_agent[i]))}
                 for i, a in enumerate(agents)}
        observations = self._observations()
        if outcome.terminated or outcome.truncated:
            self.agents = []
        if self.render_mode == "human":
            self.render()
        return observations, rewards, terminations, truncations, infos

    def _joint_action(self, values: list[Any]) -> np.ndarray:
        """The agents' actions as one checked (n, A) array: NumPy arrays are checked
        together; anything else, or a batch that fails, agent by agent, so that the error
        names the agent (``validation.check_action``)."""
        if all(type(v) is np.ndarray for v in values):
            try:
                return check_actions(np.array(values), (len(values), self._num_actuators))
            except ValueError:
                pass
        return np.stack([check_action(a, v, self._num_actuators)
                         for a, v in zip(self.agents, values)])

    def _observations(self) -> dict[str, Any]:
        agents = self.possible_agents
        if self.flatten_observations:
            return dict(zip(agents, self.game.observe_flat()[:, self._flat_columns]))
        batch = self.game.observe()
        return {agent: {k: v[i] for k, v in batch.items()} for i, agent in enumerate(agents)}

    # ------------------------------------------------------------ game state
    def _state_vector(self) -> np.ndarray:
        d = self.game.scene.data
        p = self.game.pitch
        return np.concatenate([d.qpos, d.qvel, d.act, [p.half_length, p.half_width]]
                              ).astype(np.float32)

    def state(self) -> np.ndarray:
        """Global state, float32 like the observations: qpos, qvel, actuator activations,
        arena half extents."""
        return self._state_vector()

    def pitch(self) -> dict[str, float]:
        """Current field geometry: length, width, goal_width, goal_height (full extents, m)."""
        return self.game.pitch.as_dict()

    def match_state(self) -> dict[str, Any]:
        """Ball and player state after the latest reset/step (see docs/observations.md)."""
        return self.game.match_state()

    @property
    def config(self) -> dict[str, Any]:
        """The constructor keywords of this env (rebuild it with ``parallel_env(**config)``)."""
        return dict(self._kwargs)

    @property
    def walker_version(self) -> str:
        """CMU humanoid model version ("2020" or "2019"), as NPMP decoders record it."""
        return self.game.scene.walker_version

    @property
    def control_timestep(self) -> float:
        return self.game.scene.control_timestep

    # --------------------------------------------------------------- render
    def render(self):
        if self._renderer is None:
            return None
        scene = self.game.scene
        return self._renderer.render(scene.data, scene.pitch.half_length, scene.pitch.half_width)

    def render_qpos(self, qpos: np.ndarray, pitch: dict[str, float]) -> np.ndarray:
        """Renders a recorded configuration (qpos, and ``pitch()`` of its episode)."""
        import mujoco

        if self.render_mode != "rgb_array":
            raise RuntimeError("render_qpos needs render_mode='rgb_array'")
        scene = self.game.scene
        if np.shape(qpos) != (scene.model.nq,):
            raise ValueError(f"qpos must have shape ({scene.model.nq},), got {np.shape(qpos)}")
        depth = constants.GOAL_SIZE[0]
        scene.set_pitch(pitch["length"] / 2 + 2 * depth, pitch["width"] / 2 + 2 * depth)
        scene.data.qpos[:] = qpos
        mujoco.mj_kinematics(scene.model, scene.data)
        return self.render()

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()

    # -------------------------------------------------------------- pickling
    def __getstate__(self) -> dict[str, Any]:
        d = self.game.scene.data
        return {
            "kwargs": self._kwargs,
            "rng": None if self._rng is None else self._rng.bit_generator.state,
            "game_rng": self.game.rng.bit_generator.state,
            "agents": list(self.agents),
            "has_reset": self._has_reset,
            "physics": (d.qpos.copy(), d.qvel.copy(), d.act.copy(), d.ctrl.copy(),
                        d.qacc_warmstart.copy(), d.time),
            "pitch": (self.game.pitch.half_length, self.game.pitch.half_width),
            "counters": (self.game.step_count, self.game.last_touch, self.game.last_goal,
                         self.game.goals.copy()),
            "contacts": (self.game.contacts.fallen.copy(), self.game.contacts._steps_clear.copy(),
                         self.game.contacts.touch.copy()),
            "prev_action": self.game.observations.prev_action.copy(),
        }

    def __setstate__(self, state: dict[str, Any]) -> None:
        import mujoco

        self.__init__(**state["kwargs"])
        if state["rng"] is not None:
            self._rng = np.random.default_rng()
            self._rng.bit_generator.state = state["rng"]
        self.game.rng = np.random.default_rng()
        self.game.rng.bit_generator.state = state["game_rng"]
        self.agents = state["agents"]
        self._has_reset = state.get("has_reset", bool(self.agents))
        self.game.scene.set_pitch(*state["pitch"])
        d = self.game.scene.data
        qpos, qvel, act, ctrl, warmstart, d.time = state["physics"]
        d.qpos[:], d.qvel[:], d.act[:], d.ctrl[:] = qpos, qvel, act, ctrl
        mujoco.mj_forward(self.game.scene.model, d)
        d.qacc_warmstart[:] = warmstart
        g = self.game
        g.step_count, g.last_touch, g.last_goal, goals = state["counters"]
        g.goals[:] = goals
        fallen, clear, touch = state["contacts"]
        g.contacts.fallen[:], g.contacts._steps_clear[:], g.contacts.touch[:] = fallen, clear, touch
        g.observations.prev_action[:] = state["prev_action"]
