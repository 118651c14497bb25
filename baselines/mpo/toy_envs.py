"""A tiny multi-channel Gymnasium task for smoke tests and examples.

``PointMassEnv``: move a 2-D point to a random goal. Rewards come in two channels,
flat info keys ``info["reward_closeness"] = -|p - g|`` and ``info["reward_effort"] =
-0.05 |a|^2`` (``football_env.rewards.channel_key``; 0.0 at reset), and the scalar env
reward is their sum, so it exercises the multi-channel critic the football drills use.
With ``dict_obs=True`` the observation is a Dict (``position``, ``goal``) instead of a Box.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from football_env.rewards import channel_key

#: The info keys of the two channels.
CLOSENESS_KEY, EFFORT_KEY = channel_key("closeness"), channel_key("effort")


class PointMassEnv(gym.Env):
    metadata: dict[str, Any] = {"render_modes": []}

    def __init__(self, episode_length: int = 30, dict_obs: bool = False) -> None:
        self.episode_length, self.dict_obs = episode_length, dict_obs
        box = gym.spaces.Box(-2.0, 2.0, (2,), np.float32)
        self.observation_space = (
            gym.spaces.Dict({"position": box, "goal": box}) if dict_obs
            else gym.spaces.Box(-2.0, 2.0, (4,), np.float32)
        )
        self.action_space = gym.spaces.Box(-1.0, 1.0, (2,), np.float32)

    def _obs(self) -> Any:
        if self.dict_obs:
            return {"position": self._p.copy(), "goal": self._g.copy()}
        return np.concatenate([self._p, self._g]).astype(np.float32)

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[Any, dict]:
        super().reset(seed=seed)
        self._p = self.np_random.uniform(-1, 1, 2).astype(np.float32)
        self._g = self.np_random.uniform(-1, 1, 2).astype(np.float32)
        self._t = 0
        return self._obs(), {CLOSENESS_KEY: 0.0, EFFORT_KEY: 0.0}

    def step(self, action: np.ndarray) -> tuple[Any, float, bool, bool, dict]:
        a = np.clip(np.asarray(action, np.float32), -1.0, 1.0)
        self._p = np.clip(self._p + 0.15 * a, -2.0, 2.0).astype(np.float32)
        self._t += 1
        closeness = -float(np.linalg.norm(self._p - self._g))
        effort = -0.05 * float(np.sum(a**2))
        reward = closeness + effort
        truncated = self._t >= self.episode_length
        return self._obs(), reward, False, truncated, {CLOSENESS_KEY: closeness,
                                                       EFFORT_KEY: effort}
