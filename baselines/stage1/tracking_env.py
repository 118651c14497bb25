"""Mocap tracking environment (paper, Section 3.2; dm_control ``reference_pose/tracking.py``).

The CMU humanoid (V2019, the paper's body, by default; V2020 optional) follows
a reference snippet from a random start step, initialised in the reference pose
(qpos, qvel, actuator state) at that step. It observes its proprioception (the keys of
``football_env.observations.proprioception_keys``, so a controller trained here
drives the football env and drills) and ``reference``: the next ``k`` reference
frames relative to itself. The reward is CoMic (``baselines.stage1.rewards``);
an episode terminates when the termination error exceeds the threshold
(0.3, dm_control's default) and is truncated when the reference runs out.

Observation ``reference`` (float32, ``k * per_frame``), for each ref step s in
``ref_steps``, frame i = t + s, all in the walker's root frame (metres, radians):

==================  =====  =========================================================
part                size   meaning
==================  =====  =========================================================
joints              56     reference joint angles minus current ones
root_pos            3      reference root position minus current, egocentric
bodies_pos          3 B    reference body positions minus current, egocentric
root_quat           4      current-to-reference root rotation (w, x, y, z)
appendages          15     reference appendages (hands, feet, head), reference frame
==================  =====  =========================================================
"""

from __future__ import annotations

from collections.abc import Sequence

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium import spaces

from baselines.mocap.clip import Clip
from baselines.mocap.humanoid import ROOT_QPOS, HumanoidKinematics
from baselines.stage1.rewards import COMIC_CHANNELS, comic_reward, termination_error
from football_env import constants
from football_env.observations import ObservationBuilder, proprioception_keys
from football_env.rewards import channel_key
from football_env.scene import Scene
from football_env.validation import check_action

REFERENCE_KEY = "reference"
_PARKED_BALL = (-20.0, -15.0, constants.BALL_RADIUS)


def _quat_conj(q: np.ndarray) -> np.ndarray:
    return q * np.array([1.0, -1.0, -1.0, -1.0])


def _quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    w1, x1, y1, z1 = np.moveaxis(a, -1, 0)
    w2, x2, y2, z2 = np.moveaxis(b, -1, 0)
    return np.stack([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                     w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2],
                    axis=-1)


class TrackingEnv(gym.Env):
    """Track one of ``clips`` (chosen uniformly per episode) with the CMU humanoid.

    Args:
      clips: reference snippets at the control timestep.
      ref_steps: future frames observed (default 1..5, dm_control/MoCapAct's choice).
      termination_threshold: termination error threshold (dm_control default 0.3).
      min_steps: a random start leaves at least this many steps to track.
      random_start: start at a random step (True) or always at step 0.
      walker_version: "2019" (default, the paper's body) or "2020" (1.2x rescaled).
      physics_timestep, control_timestep: seconds; clips must use ``control_timestep``.
      normalise_reward: divide the CoMic reward by its maximum 1.45.

    ``reset(options={"clip": i, "start_step": s})`` picks the clip and start.
    ``info``: ``termination_error``, ``reward_<name>`` (float, one per channel of
    ``rewards.COMIC_CHANNELS``; 0.0 at reset), ``step_index``, ``clip_index``,
    ``reference_ctrl`` (controls of the next reference pose).
    """

    metadata = {"render_modes": []}

    def __init__(self, clips: Sequence[Clip], ref_steps: Sequence[int] = (1, 2, 3, 4, 5),
                 termination_threshold: float = 0.3, min_steps: int = 10,
                 random_start: bool = True, walker_version: str = "2019",
                 physics_timestep: float = constants.PHYSICS_TIMESTEP,
                 control_timestep: float = constants.CONTROL_TIMESTEP,
                 normalise_reward: bool = False):
        if not clips:
            raise ValueError("TrackingEnv needs at least one clip")
        self.ref_steps = np.sort(np.asarray(ref_steps, dtype=int))
        if self.ref_steps[0] < 1:
            raise ValueError("ref_steps must be >= 1")
        self.max_ref = int(self.ref_steps[-1])
        for c in clips:
            if abs(c.dt - control_timestep) > 1e-9:
                raise ValueError(f"clip {c.name!r} has dt {c.dt}, env control step "
                                 f"{control_timestep}")
            if c.num_steps < self.max_ref + 2:
                raise ValueError(f"clip {c.name!r} is too short ({c.num_steps} steps)")
        self.clips = list(clips)
        self.threshold = termination_threshold
        self.min_steps = min_steps
        self.random_start = random_start
        self.normalise_reward = normalise_reward
        self.scene = Scene(1, 0, walker="humanoid", walker_version=walker_version,
                           physics_timestep=physics_timestep, control_timestep=control_timestep)
        self.kin = HumanoidKinematics(self.scene)
        self.builder = ObservationBuilder(self.scene, include_others=False, include_arena=False)
        self.proprio_keys = proprioception_keys(self.scene)
        self.walker_version = walker_version
        self.control_timestep = control_timestep
        if any(c.joint_names != self.kin.joint_names for c in clips):
            raise ValueError("clip joint order differs from the walker's actuator order")
        self.references = [self.kin.features(c.qpos, c.qvel) for c in self.clips]
        self.reference_ctrls = [self.kin.pose_to_ctrl(r["joints"]) for r in self.references]
        self._walker = self._empty_features()
        self.clip_index, self.step_index, self.start_step = 0, 0, 0
        self.scene.place_ball(_PARKED_BALL)
        self._reset_to(0, 0)
        sample = self._observe()
        self.observation_space = spaces.Dict(
            {k: spaces.Box(-np.inf, np.inf, v.shape, np.float32) for k, v in sample.items()})
        self.action_space = spaces.Box(-1.0, 1.0, (self.scene.num_actuators,), np.float32)

    # ----------------------------------------------------------------- helpers
    def _empty_features(self) -> dict[str, np.ndarray]:
        nb, na = len(self.kin.tracking_bodies), len(self.kin.appendage_bodies)
        return {"position": np.zeros((1, 3)), "quaternion": np.zeros((1, 4)),
                "center_of_mass": np.zeros((1, 3)), "body_positions": np.zeros((1, nb, 3)),
                "body_quaternions": np.zeros((1, nb, 4)), "appendages": np.zeros((1, na, 3))}

    def _read_walker(self) -> dict[str, np.ndarray]:
        d, s = self.scene.data, self.scene
        self.kin.read_features(d, self._walker, 0)
        out = {k: v[0] for k, v in self._walker.items()}
        out["joints"] = d.qpos[s.joint_qpos[0]].copy()
        out["joints_velocity"] = d.qvel[s.joint_qvel[0]].copy()
        return out

    def _reference_at(self, i: int) -> dict[str, np.ndarray]:
        return {k: v[i] for k, v in self.references[self.clip_index].items()}

    def _reset_to(self, clip: int, start: int) -> None:
        s, d = self.scene, self.scene.data
        self.clip_index, self.start_step, self.step_index = clip, start, start
        c = self.clips[clip]
        self.kin.set_state(d, c.qpos[start], c.qvel[start])
        ctrl = self.reference_ctrls[clip][start]
        if s.actuator_act is not None:
            d.act[s.actuator_act[0]] = ctrl
        d.ctrl[s.actuator_ids[0]] = ctrl
        self.builder.prev_action[0] = ctrl
        self.scene.place_ball(_PARKED_BALL)
        mujoco.mj_forward(s.model, d)
        self._walker_now = self._read_walker()

    def reference_features(self) -> np.ndarray:
        """The ``reference`` observation (see the module docstring) at the current step."""
        ref = self.references[self.clip_index]
        w = self._walker_now
        idx = self.step_index + self.ref_steps
        xmat = self.scene.data.xmat[self.kin.root_body].reshape(3, 3)
        k = len(idx)
        joints = ref["joints"][idx] - w["joints"]
        root = (ref["position"][idx] - w["position"]) @ xmat
        bodies = ((ref["body_positions"][idx] - w["body_positions"]) @ xmat).reshape(k, -1)
        quat = _quat_mul(_quat_conj(w["quaternion"])[None], ref["quaternion"][idx])
        app = ref["appendages"][idx].reshape(k, -1)
        return np.concatenate([joints, root, bodies, quat, app], axis=1).ravel()

    def _observe(self) -> dict[str, np.ndarray]:
        out = self.proprioception()
        out[REFERENCE_KEY] = np.nan_to_num(self.reference_features()).astype(np.float32)
        return out

    def reference_ctrl(self) -> np.ndarray:
        """Controls that hold the next reference pose (for residual experts)."""
        c = self.reference_ctrls[self.clip_index]
        return c[min(self.step_index + 1, len(c) - 1)]

    @property
    def last_start(self) -> int:
        """Last step an episode of the current clip can start from (keeps ``min_steps``)."""
        T = self.clips[self.clip_index].num_steps
        return max(0, T - 1 - self.max_ref - self.min_steps)

    @property
    def final_step(self) -> int:
        """Step index at which the episode is truncated (the reference future runs out)."""
        return self.clips[self.clip_index].num_steps - 1 - self.max_ref

    # --------------------------------------------------------------- gym API
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        options = options or {}
        clip = int(options.get("clip", self.np_random.integers(len(self.clips))))
        self.clip_index = clip
        if "start_step" in options:
            start = int(options["start_step"])
        elif self.random_start:
            start = int(self.np_random.integers(self.last_start + 1))
        else:
            start = 0
        if not 0 <= start <= self.final_step - 1:
            raise ValueError(f"start_step {start} outside [0, {self.final_step - 1}]")
        self._reset_to(clip, start)
        return self._observe(), self._info(0.0, _ZERO_CHANNELS)

    def apply(self, action) -> bool:
        """One control step of the physics with ``action`` (clipped to [-1, 1]); False if unstable.

        ``Scene.step_physics``, as football and the drills step (a MuJoCo
        instability warning also counts as unstable).
        """
        s = self.scene
        ctrl = check_action("walker", action, s.num_actuators)
        s.data.ctrl[s.actuator_ids[0]] = ctrl
        self.builder.prev_action[0] = ctrl
        unstable = s.step_physics()
        self._walker_now = self._read_walker()
        return not unstable

    def proprioception(self) -> dict[str, np.ndarray]:
        """The proprioceptive part of the observation (no reference)."""
        obs = self.builder.build()
        return {k: np.nan_to_num(obs[k][0]) for k in self.proprio_keys}

    def step(self, action):
        unstable = not self.apply(action)
        self.step_index += 1
        reference = self._reference_at(self.step_index)
        error = termination_error(self._walker_now, reference)
        reward, channels = comic_reward(self._walker_now, reference, error, self.threshold,
                                        self.normalise_reward)
        terminated = bool(unstable or error > self.threshold)
        truncated = bool(not terminated and self.step_index >= self.final_step)
        obs = self._observe()
        info = self._info(error, channels)
        return obs, (0.0 if unstable else reward), terminated, truncated, info

    def _info(self, error: float, channels: dict[str, float]) -> dict:
        return {"termination_error": error,
                **{_CHANNEL_KEYS[k]: v for k, v in channels.items()},
                "step_index": self.step_index, "clip_index": self.clip_index,
                "reference_ctrl": self.reference_ctrl().copy()}


#: ``{channel: info key}`` of the CoMic channels, and their reset values.
_CHANNEL_KEYS = {c: channel_key(c) for c in COMIC_CHANNELS}
_ZERO_CHANNELS = dict.fromkeys(COMIC_CHANNELS, 0.0)


class FlatObservation(gym.ObservationWrapper):
    """Concatenates a Dict observation in a fixed key order (proprioception, then ``reference``)."""

    def __init__(self, env: gym.Env, keys: Sequence[str]):
        super().__init__(env)
        self.keys = tuple(keys)
        size = sum(int(np.prod(env.observation_space[k].shape)) for k in self.keys)
        self.observation_space = spaces.Box(-np.inf, np.inf, (size,), np.float32)

    def observation(self, observation):
        return np.concatenate([np.ravel(observation[k]) for k in self.keys]).astype(np.float32)


class ResidualAction(gym.ActionWrapper):
    """Expert action = controls of the next reference pose + ``scale`` * policy output.

    A deviation from MoCapAct (which learns absolute actions) that makes tiny CPU
    budgets usable; the applied, absolute controls are what rollouts store.
    """

    def __init__(self, env: gym.Env, scale: float = 0.3):
        super().__init__(env)
        self.scale = scale

    def action(self, action):
        base = self.env.unwrapped.reference_ctrl()
        return np.clip(base + self.scale * np.asarray(action), -1.0, 1.0)


def expert_env(clips: Sequence[Clip], residual_scale: float | None = 0.3, **kwargs) -> gym.Env:
    """The flat-observation (residual) tracking env experts are trained on."""
    env: gym.Env = TrackingEnv(clips, **kwargs)
    keys = env.proprio_keys + (REFERENCE_KEY,)
    env = FlatObservation(env, keys)
    if residual_scale:
        env = ResidualAction(env, residual_scale)
    return env


__all__ = ["ROOT_QPOS", "REFERENCE_KEY", "TrackingEnv", "FlatObservation", "ResidualAction",
           "expert_env"]
