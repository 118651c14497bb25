"""Stable-Baselines3's ``VecEnv`` over a Gymnasium 1.x vector env (one process, no pickling).

SB3 steps ``VecEnv`` objects (``DummyVecEnv``: envs one after another; ``SubprocVecEnv``:
one process per env). This suite's vector envs (``gym.make_vec(id, n,
vectorization_mode="vector_entry_point")``: matches or drills stepped by native threads in
one process) give SB3 all cores without subprocesses::

    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecMonitor
    from wrappers import SB3VecEnv

    venv = VecMonitor(SB3VecEnv.make("HumanoidFollow-v0", num_envs=4))
    PPO("MultiInputPolicy", venv).learn(100_000)

SB3's conventions, as ``DummyVecEnv`` has them: an ended env is reset within the step that
ended it (the vector env runs in Gymnasium's ``SAME_STEP`` autoreset mode); ``infos[i]`` of
that step is the last step's info, with the last observation under
``"terminal_observation"`` (the new episode's reset info goes to ``reset_infos``);
``infos[i]["TimeLimit.truncated"]`` (every step) tells a time limit from a termination;
``seed(s)`` seeds env i with ``s + i`` at the next reset. Episode statistics come from
``VecMonitor`` (per-env ``Monitor`` wrappers cannot be applied inside a vector env).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode
from stable_baselines3.common.vec_env.base_vec_env import VecEnv


def _unbatch_infos(infos: dict[str, Any], n: int) -> list[dict[str, Any]]:
    """Gymnasium's batched infos (every key an array, masks under ``_key``) -> one dict per env."""
    out: list[dict[str, Any]] = [{} for _ in range(n)]
    for key, value in infos.items():
        if key.startswith("_") or key in ("final_obs", "final_info"):
            continue
        mask = infos.get(f"_{key}", np.ones(n, bool))
        if isinstance(value, dict):
            value = _unbatch_infos(value, n)
        for i in np.flatnonzero(mask):
            out[i][key] = value[i]
    return out


class SB3VecEnv(VecEnv):
    """SB3 ``VecEnv`` of ``envs`` (a Gymnasium ``VectorEnv`` in ``SAME_STEP`` autoreset)."""

    def __init__(self, envs: gym.vector.VectorEnv):
        mode = envs.metadata.get("autoreset_mode")
        if mode is not None and AutoresetMode(mode) != AutoresetMode.SAME_STEP:
            raise ValueError(f"SB3VecEnv needs a vector env in AutoresetMode.SAME_STEP (SB3 "
                             f"resets ended envs within the step), got {mode}; build it with "
                             "autoreset_mode=AutoresetMode.SAME_STEP or SB3VecEnv.make")
        self.envs = envs
        self._actions: np.ndarray | None = None
        super().__init__(envs.num_envs, envs.single_observation_space,
                         envs.single_action_space)

    @classmethod
    def make(cls, env_id: str, num_envs: int, **kwargs: Any) -> SB3VecEnv:
        """``gym.make_vec(env_id, num_envs, vectorization_mode="vector_entry_point")`` (the
        suite's ids: one process, native threads) in SAME_STEP autoreset; ``kwargs`` go to
        the env."""
        return cls(gym.make_vec(env_id, num_envs, vectorization_mode="vector_entry_point",
                                autoreset_mode=AutoresetMode.SAME_STEP, **kwargs))

    def reset(self):
        seeds = [None if s is None else int(s) for s in self._seeds]
        options = self._options[0] if self._options and self._options[0] else None
        obs, infos = self.envs.reset(seed=seeds if any(s is not None for s in seeds) else None,
                                     options=options)
        self.reset_infos = _unbatch_infos(infos, self.num_envs)
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions)

    def step_wait(self):
        obs, rewards, terminated, truncated, infos = self.envs.step(self._actions)
        dones = np.logical_or(terminated, truncated)
        out = _unbatch_infos(infos, self.num_envs)
        final_obs = infos.get("final_obs")
        if dones.any():  # an ended env's infos are its last step's, as in DummyVecEnv
            finals = _unbatch_infos(infos["final_info"], self.num_envs)
            for i in np.flatnonzero(dones):
                self.reset_infos[i], out[i] = out[i], finals[i]
        for i, info in enumerate(out):
            info["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
            if dones[i]:
                info["terminal_observation"] = final_obs[i]
        return obs, np.asarray(rewards, np.float32), dones, out

    def close(self) -> None:
        self.envs.close()

    # SB3 reaches sub-envs' attributes through these; a vector env is one object.
    def get_attr(self, attr_name: str, indices: Any = None) -> list[Any]:
        subs = getattr(self.envs, "envs", None)
        if subs is not None:
            return [getattr(subs[i], attr_name) for i in self._get_indices(indices)]
        return [getattr(self.envs, attr_name)] * len(list(self._get_indices(indices)))

    def set_attr(self, attr_name: str, value: Any, indices: Any = None) -> None:
        raise NotImplementedError("SB3VecEnv cannot set attributes of envs inside a vector env")

    def env_method(self, method_name: str, *method_args: Any, indices: Any = None,
                   **method_kwargs: Any) -> list[Any]:
        raise NotImplementedError("SB3VecEnv cannot call methods of envs inside a vector env")

    def env_is_wrapped(self, wrapper_class: type, indices: Any = None) -> list[bool]:
        return [False] * len(list(self._get_indices(indices)))

    def get_images(self) -> Sequence[np.ndarray | None]:
        return [None] * self.num_envs
