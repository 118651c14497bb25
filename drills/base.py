"""The drill base class: one humanoid and the ball on the football scene, as a Gymnasium env.

Paper, Section 3.3 "Stage 2: Acquiring Transferable Mid Level Skills": the drills use
the football embodiment, ball and pitch, so a drill is a ``football_env.scene.Scene``
with one home player and no opponents, stepped exactly like ``FootballGame.step``
(dm_control's ``mj_step2`` / ``mj_step1`` substep loop, the same contact tracker and
instability test). A drill subclass only samples its episode, adds its context
observations and computes its reward channels.

Actions: 56 desired joint positions; NaN/inf or a wrong shape raise ``ValueError``
(``football_env.validation.check_action``), values outside [-1, 1] are clipped.
"""

from __future__ import annotations

import copy
from collections.abc import Mapping
from typing import Any, ClassVar

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium import spaces

from drills.config import DrillConfig, make_config
from drills.render import Marker, draw_markers
from football_env import constants
from football_env.events import ContactTracker
from football_env.observations import ARENA_KEYS, ObservationBuilder, to_egocentric
from football_env.render import MatchRenderer
from football_env.rewards import channel_key
from football_env.scene import Scene, half_size_from_area
from football_env.validation import check_action, check_render, check_seed

#: Metres a placed player keeps from the hoardings.
_WALL_CLEARANCE = 0.5


class DrillEnv(gym.Env):
    """Base class of the four drills (not registered itself).

    Subclasses set the class attributes below and implement ``_place``, ``_context``
    and ``_channels``; optionally ``_setup``, ``_terminated``, ``_on_substep``, ``_episode_steps``,
    ``_markers`` and ``_info``.

    Args:
      render_mode: None, "rgb_array" or "human".
      scene: a compiled scene to use instead of compiling one (``replica``).
      **overrides: fields of the drill's config dataclass (``config_class``).
    """

    metadata = {"render_modes": ["human", "rgb_array"],
                "render_fps": int(round(1.0 / constants.CONTROL_TIMESTEP))}

    config_class: ClassVar[type[DrillConfig]] = DrillConfig
    #: Channels summed into the environment reward (appendix "Shaping Rewards").
    reward_terms: ClassVar[tuple[str, ...]] = ()
    #: The channel the paper's fitness sums (Section 3.3 "Fitness Measure").
    fitness_channel: ClassVar[str] = ""
    #: Every channel, reported as ``info["reward_<name>"]`` (``rewards.channel_key``).
    channels: ClassVar[tuple[str, ...]] = ()
    #: ``{channel: info key}`` of ``channels``, computed once per class.
    _channel_keys: ClassVar[dict[str, str]] = {}
    #: Football observation keys beyond proprioception that the drill observes.
    football_keys: ClassVar[tuple[str, ...]] = ()
    #: Of the drill's context, what a transferable prior may see (appendix
    #: "Drill Expert and Prior Policy Observation": the intersection with football's).
    prior_context_keys: ClassVar[tuple[str, ...]] = ()
    #: Whether the drill uses the ball (follow parks it outside the hoardings).
    uses_ball: ClassVar[bool] = True
    #: Instance attributes that make up the episode state (pickled with the physics).
    task_state: ClassVar[tuple[str, ...]] = ()

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        cls._channel_keys = {c: channel_key(c) for c in cls.channels}

    def __init__(self, render_mode: str | None = None, *, scene: Scene | None = None,
                 **overrides: Any):
        self.config = make_config(self.config_class(), overrides,
                                  owner=f"{type(self).__name__}.__init__")
        c = self.config
        unknown = sorted(set(c.shaping_weights) - set(self.channels))
        if unknown:
            raise ValueError(f"shaping_weights names unknown channels {unknown}; "
                             f"{type(self).__name__} has {list(self.channels)}")
        check_render(render_mode, self.metadata["render_modes"], c.render_width, c.render_height)
        self.render_mode = render_mode
        if scene is None:
            scene = Scene(1, 0, c.walker, c.walker_version, c.physics_timestep,
                          c.control_timestep)
        elif (scene.num_home, scene.num_away, scene.walker_kind, scene.walker_version,
              scene.physics_timestep, scene.control_timestep) != (
                  1, 0, c.walker, c.walker_version, c.physics_timestep, c.control_timestep):
            raise ValueError("scene was compiled for another walker or timestep")
        self.scene = scene
        self.metadata = dict(self.metadata, render_fps=int(round(1.0 / c.control_timestep)))
        self.contacts = ContactTracker(self.scene)
        include_arena = bool(set(ARENA_KEYS) & set(self.football_keys))
        self.observations = ObservationBuilder(self.scene, include_others=False,
                                               include_arena=include_arena)
        self.proprio_keys: tuple[str, ...] = self.observations.proprio_keys
        self.max_steps = int(round(c.time_limit / c.control_timestep))
        self.step_count = 0
        self.touches = 0
        self._episode_over = True
        self._has_reset = False
        self._renderer = (MatchRenderer(self.scene.model, render_mode, c.render_width,
                                        c.render_height) if render_mode is not None else None)
        self.action_space = spaces.Box(-1.0, 1.0, (self.scene.num_actuators,), np.float32)
        self._setup()
        # One throwaway episode sizes the observation space.
        self._reset_physics(np.random.default_rng(0))
        sample = self._observe()
        self.observation_keys: tuple[str, ...] = tuple(sample)
        context = set(self._context())
        self.observation_space = spaces.Dict(
            {k: spaces.Box(*(self._context_bounds(k) if k in context else
                             self.observations.bounds(k, v.shape)), v.shape, np.float32)
             for k, v in sample.items()})

    def replica(self, share_model: bool = False) -> DrillEnv:
        """A new drill with this one's config on ``scene.replica(share_model)`` (no
        recompilation, no rendering); it steps exactly like a drill compiled on its own."""
        import dataclasses

        fields = {f.name: getattr(self.config, f.name) for f in dataclasses.fields(self.config)}
        return type(self)(scene=self.scene.replica(share_model), **fields)

    # ----------------------------------------------------------- subclass API
    def _setup(self) -> None:
        """Per-instance constants derived from ``self.config`` (before the first placement)."""

    def _place(self, rng: np.random.Generator) -> None:
        """Samples the episode: places the player (and ball, target) on ``self.scene``."""
        raise NotImplementedError

    def _context(self) -> dict[str, np.ndarray]:
        """The drill's own observation entries (beyond football's keys)."""
        return {}

    def _channels(self) -> dict[str, float]:
        """Every reward channel of the step just simulated."""
        raise NotImplementedError

    def _context_bounds(self, key: str) -> tuple[float, float]:
        """(low, high) of a context key (default unbounded)."""
        return -np.inf, np.inf

    def _terminated(self) -> bool:
        return False

    def _on_substep(self) -> None:
        """Called after every physics substep (e.g. goal detection)."""

    def _episode_steps(self) -> int:
        return self.max_steps

    def _markers(self) -> list[Marker]:
        return []

    def _info(self) -> dict[str, Any]:
        return {}

    # ------------------------------------------------------------- helpers
    @property
    def pitch(self):
        return self.scene.pitch

    def field_room(self) -> np.ndarray:
        """Half extents (2,) of the field shrunk by ``field_margin``: where targets may go."""
        p = self.scene.pitch
        return np.array([p.field_half_length, p.field_half_width]) - self.config.field_margin

    def player_xy(self) -> np.ndarray:
        return self.scene.player_pos()[0, :2].copy()

    def ball_xy(self) -> np.ndarray:
        return self.scene.ball_pos()[:2].copy()

    def egocentric(self, points_xy: np.ndarray) -> np.ndarray:
        """Ground points (k, 2) (z = 0) as (k, 3) offsets in the player's root frame (m).

        Three components, like ``ball_ego_position``: the CMU humanoid's root frame has
        its forward axis out of the horizontal plane, so a 2-d projection would lose it.
        """
        s = self.scene
        xmat = s.data.xmat[s.root_body[:1]].reshape(1, 3, 3)
        points = np.atleast_2d(points_xy)
        world = np.concatenate([points, np.zeros((len(points), 1))], axis=1)
        return to_egocentric((world - s.player_pos()[0])[None], xmat)[0]

    def place_player_near(self, rng: np.random.Generator, centre: np.ndarray,
                          distance: tuple[float, float]) -> None:
        """Player at a uniform bearing and a distance in ``distance`` from ``centre``, any yaw
        (clipped to stay ``_WALL_CLEARANCE`` inside the hoardings)."""
        angle = rng.uniform(-np.pi, np.pi)
        r = rng.uniform(*distance)
        xy = np.asarray(centre) + r * np.array([np.cos(angle), np.sin(angle)])
        p = self.scene.pitch
        inside = np.array([p.half_length, p.half_width]) - _WALL_CLEARANCE
        x, y = np.clip(xy, -inside, inside)
        self.scene.place_walker(0, x, y, rng.uniform(-np.pi, np.pi))

    def place_ball_at_rest(self, xy: np.ndarray) -> None:
        """Ball resting on the ground at ``xy`` (the ball body's origin is its bottom)."""
        self.scene.place_ball((float(xy[0]), float(xy[1]), 0.0))

    def _park_ball(self) -> None:
        """Ball at rest outside the hoardings, out of the player's reach (follow)."""
        p = self.scene.pitch
        self.scene.place_ball((p.half_length + 2.0, p.half_width + 2.0, 0.0))

    # ---------------------------------------------------------------- reset
    def _sample_pitch(self, rng: np.random.Generator) -> tuple[float, float]:
        if self.config.pitch_half_size is not None:
            return tuple(self.config.pitch_half_size)
        area = rng.uniform(constants.MIN_AREA_PER_PLAYER, constants.MAX_AREA_PER_PLAYER)
        return half_size_from_area(4 * area)

    def _reset_physics(self, rng: np.random.Generator) -> None:
        s = self.scene
        mujoco.mj_resetData(s.model, s.data)
        s.set_pitch(*self._sample_pitch(rng))
        for _ in range(constants.MAX_SPAWN_RETRIES + 1):
            if not self.uses_ball:
                self._park_ball()
            self._place(rng)
            mujoco.mj_forward(s.model, s.data)
            if not s.entities_overlap():
                break
        else:
            raise RuntimeError(f"{type(self).__name__}: no overlap-free start in "
                               f"{constants.MAX_SPAWN_RETRIES} tries")
        self.contacts.begin_step()
        self.contacts.reset()
        self.observations.prev_action[:] = 0.0
        self.step_count = 0
        self.touches = 0

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Starts an episode. ``seed``: None or a non-negative integer. ``options``: None or
        empty; a drill samples its own episode, so placements (the football env's
        ``ball_pos`` / ``player_pos`` / ``player_yaw``) and other keys are rejected, before
        anything changes."""
        seed = check_seed(seed)
        if options is not None and not isinstance(options, Mapping):
            raise TypeError(f"options must be None or an empty dict, got "
                            f"{type(options).__name__}")
        if options:
            raise ValueError(f"{type(self).__name__} takes no reset options (a drill samples "
                             f"its own episode), got keys {sorted(map(str, options))}")
        super().reset(seed=seed)
        self._reset_physics(self.np_random)
        self._episode_over = False
        self._has_reset = True
        if self.render_mode == "human":
            self.render()
        return self._observe(), self._make_info(dict.fromkeys(self.channels, 0.0), False)

    # ----------------------------------------------------------------- step
    def step(self, action):
        if self._episode_over:
            if not self._has_reset:
                raise RuntimeError("step() called before reset(); call reset() first")
            raise RuntimeError("step() called after the episode ended; call reset() first")
        s = self.scene
        action = check_action("player", action, s.num_actuators)
        s.data.ctrl[s.actuator_ids[0]] = action
        self.observations.prev_action[0] = action
        unstable = self.contacts.step_physics(self._on_substep)
        self.step_count += 1
        touched = bool(self.contacts.touch[0])
        self.touches += touched
        channels = {k: float(np.nan_to_num(v)) for k, v in self._channels().items()}
        reward = sum(channels[k] for k in self.reward_terms)
        reward += sum(w * channels[k] for k, w in self.config.shaping_weights.items())
        terminated = bool(self._terminated()) and not unstable
        truncated = bool(unstable or self.step_count >= self._episode_steps())
        self._episode_over = terminated or truncated
        info = self._make_info(channels, unstable)
        observation = self._observe()
        if self.render_mode == "human":
            self.render()
        return observation, float(reward), terminated, truncated, info

    def _make_info(self, channels: dict[str, float], unstable: bool) -> dict[str, Any]:
        """The info of a step (or of reset, with zero channels): the same keys and types
        at reset and every step (``docs/drills.md``); channel ``name`` under
        ``reward_<name>``."""
        keys = self._channel_keys
        return {
            **{keys[k]: v for k, v in channels.items()},
            "fitness": channels[self.fitness_channel],
            "touched_ball": bool(self.contacts.touch[0]),
            "fallen": bool(self.contacts.fallen[0]),
            "physics_unstable": bool(unstable),
            **self._info(),
        }

    def _observe(self) -> dict[str, np.ndarray]:
        batch = self.observations.build()
        obs = {k: batch[k][0] for k in self.proprio_keys + self.football_keys}
        obs.update({k: np.asarray(v, dtype=np.float32) for k, v in self._context().items()})
        for value in obs.values():
            if not np.isfinite(value).all():
                np.nan_to_num(value, copy=False, nan=0.0, posinf=0.0, neginf=0.0)
        return obs

    def prior_observation_keys(self) -> tuple[str, ...]:
        """Keys a transferable drill prior may observe: proprioception + ``prior_context_keys``."""
        return self.proprio_keys + self.prior_context_keys

    # --------------------------------------------------------------- render
    # --------------------------------------------------------------- walker
    @property
    def walker_version(self) -> str:
        """CMU humanoid model version ("2020" or "2019"), as NPMP decoders record it."""
        return self.scene.walker_version

    @property
    def control_timestep(self) -> float:
        return self.scene.control_timestep

    def render(self):
        if self._renderer is None:
            return None
        s = self.scene
        markers = self._markers()
        return self._renderer.render(s.data, s.pitch.half_length, s.pitch.half_width,
                                     decorate=lambda scn: draw_markers(scn, markers))

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    # ------------------------------------------------------------- pickling
    def __getstate__(self) -> dict[str, Any]:
        d = self.scene.data
        return {
            "config": self.config,
            "render_mode": self.render_mode,
            "np_random": None if self._np_random is None else self._np_random.bit_generator.state,
            "physics": (d.qpos.copy(), d.qvel.copy(), d.act.copy(), d.ctrl.copy(),
                        d.qacc_warmstart.copy(), d.time),
            "pitch": (self.scene.pitch.half_length, self.scene.pitch.half_width),
            "counters": (self.step_count, self.touches, self._episode_over, self._has_reset),
            "contacts": (self.contacts.fallen.copy(), self.contacts._steps_clear.copy(),
                         self.contacts.touch.copy()),
            "prev_action": self.observations.prev_action.copy(),
            "task": {k: copy.deepcopy(getattr(self, k)) for k in self.task_state},
        }

    def __setstate__(self, state: dict[str, Any]) -> None:
        import dataclasses

        config = state["config"]
        self.__init__(render_mode=state["render_mode"],
                      **{f.name: getattr(config, f.name) for f in dataclasses.fields(config)})
        if state["np_random"] is not None:
            self._np_random = np.random.default_rng()
            self._np_random.bit_generator.state = state["np_random"]
        s = self.scene
        s.set_pitch(*state["pitch"])
        d = s.data
        qpos, qvel, act, ctrl, warmstart, d.time = state["physics"]
        d.qpos[:], d.qvel[:], d.act[:], d.ctrl[:] = qpos, qvel, act, ctrl
        mujoco.mj_forward(s.model, d)
        d.qacc_warmstart[:] = warmstart
        self.step_count, self.touches, self._episode_over, self._has_reset = state["counters"]
        c = self.contacts
        c.fallen[:], c._steps_clear[:], c.touch[:] = state["contacts"]
        self.observations.prev_action[:] = state["prev_action"]
        for k, v in state["task"].items():
            setattr(self, k, v)
