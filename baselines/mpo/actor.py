"""Acting: a batched, recurrent Gaussian policy for many agents at once.

The actor owns a copy of the policy network and one recurrent state row per agent, so the same
class serves a single environment, a vector of environments, or an inference server batching
requests from many players. Parameters are pushed from the learner with ``load_policy``.

Action bounds (Acme convention): the Gaussian lives in the unbounded space; the environment
receives ``clip(a, -1, 1)`` affinely mapped to the Box bounds, the replay stores the raw sample
``a`` (so behaviour log-probabilities stay exact), and the critic clips internally.
"""

from __future__ import annotations

from dataclasses import dataclass

import gymnasium as gym
import numpy as np
import torch

from baselines.mpo.config import MPOConfig
from baselines.mpo.distributions import gaussian_log_prob
from baselines.mpo.networks import PolicyNetwork, RecurrentState, map_obs, obs_to_torch


class ActionScaler:
    """Maps policy actions in [-1, 1] (after clipping) to a Box's bounds."""

    def __init__(self, space: gym.spaces.Box) -> None:
        if not (np.all(np.isfinite(space.low)) and np.all(np.isfinite(space.high))):
            raise ValueError("MPO needs a bounded Box action space")
        self.low = space.low.astype(np.float32)
        self.high = space.high.astype(np.float32)

    def to_env(self, action: np.ndarray) -> np.ndarray:
        a = np.clip(action, -1.0, 1.0)
        return self.low + 0.5 * (a + 1.0) * (self.high - self.low)


@dataclass
class ActorOutput:
    action: np.ndarray  # [B, A] raw sample (what the replay stores).
    env_action: np.ndarray  # [B, A] clipped and rescaled to the env's bounds.
    log_prob: np.ndarray  # [B] log mu(a | h) of the behaviour policy.
    state: RecurrentState  # Next recurrent state.


class Actor:
    """Samples actions for ``num_agents`` agents, carrying their recurrent states."""

    def __init__(
        self,
        observation_space: gym.Space,
        action_space: gym.spaces.Box,
        config: MPOConfig,
        seed: int = 0,
    ) -> None:
        self.policy = PolicyNetwork(observation_space, int(np.prod(action_space.shape)), config)
        self.policy.eval()
        self.scaler = ActionScaler(action_space)
        self.generator = torch.Generator().manual_seed(seed)

    def load_policy(self, state_dict: dict[str, torch.Tensor]) -> None:
        self.policy.load_state_dict(state_dict)

    def initial_state(self, num_agents: int) -> RecurrentState:
        return self.policy.initial_state(num_agents)

    @staticmethod
    def reset_state(state: RecurrentState, done: np.ndarray) -> RecurrentState:
        """Zeroes the state rows of agents whose episode (re)starts (``done [B]`` bool)."""
        if not state:
            return state
        keep = torch.as_tensor(~np.asarray(done, bool), dtype=torch.float32).unsqueeze(-1)
        return tuple(s * keep for s in state)

    @torch.no_grad()
    def act(
        self,
        observations: np.ndarray | dict[str, np.ndarray],
        state: RecurrentState,
        deterministic: bool = False,
    ) -> ActorOutput:
        """One step for a batch: ``observations`` have a leading agent axis ``B``."""
        obs = map_obs(obs_to_torch(observations), lambda x: x.unsqueeze(0))  # [1, B, ...]
        mean, std, next_state = self.policy(obs, state)
        mean, std = mean[0], std[0]
        if deterministic:
            action = mean
        else:
            action = mean + std * torch.randn(mean.shape, generator=self.generator)
        log_prob = gaussian_log_prob(action, mean, std)
        a = action.numpy()
        return ActorOutput(a, self.scaler.to_env(a), log_prob.numpy(), next_state)
