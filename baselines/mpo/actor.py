"""Acting: a batched, recurrent Gaussian policy for many agents at once.

The actor owns a copy of the policy network and one recurrent state row per agent, so the same
class serves a single environment, a vector of environments, or an inference server batching
requests from many players. Parameters are pushed from the learner with ``load_policy``.

R2D2's stored state (Kapturowski et al. 2019) for the policy and the critic: with recurrent
networks the actor also unrolls the critic's torso (its LSTM reads observations only) on what
it observes, so the recurrent state it carries, and the replay stores with each sequence, is
the policy's followed by the critic's; the learner starts both unrolls from the stored state
and burns in from there, instead of starting the critic from zeros.

Action bounds (Acme convention): the Gaussian lives in the unbounded space; for a bounded Box
the environment receives ``clip(a, -1, 1)`` affinely mapped to the Box bounds, the replay stores
the raw sample ``a`` (so behaviour log-probabilities stay exact), and the critic clips
internally. An unbounded Box (every bound infinite, e.g. the 60-d NPMP latent of
``wrappers.NPMPLatentAction``, paper Sec. 3.2) receives the Gaussian sample unchanged: the latent
is Gaussian itself, with the N(0, I) AR(1) prior as its marginal, so nothing is clipped or
rescaled. Boxes with some finite and some infinite bounds are refused.
"""

from __future__ import annotations

from dataclasses import dataclass

import gymnasium as gym
import numpy as np
import torch

from baselines.mpo.config import MPOConfig
from baselines.mpo.distributions import gaussian_log_prob
from baselines.mpo.networks import (
    PolicyNetwork,
    RecurrentState,
    RecurrentTorso,
    map_obs,
    obs_to_torch,
)

#: Prefix of the critic torso's parameters in the acting weights (``Learner.policy_state_dict``).
CRITIC_TORSO = "critic_torso."


def is_bounded(space: gym.Space) -> bool:
    """True for a Box with finite bounds, False for ``Box(-inf, inf)``; raises otherwise."""
    if not isinstance(space, gym.spaces.Box):
        raise TypeError(f"MPO needs a Box action space, got {space}")
    low, high = np.asarray(space.low), np.asarray(space.high)
    if np.all(np.isfinite(low)) and np.all(np.isfinite(high)):
        return True
    if np.all(np.isneginf(low)) and np.all(np.isposinf(high)):
        return False
    raise ValueError(f"MPO needs every action bound finite (bounded) or every bound infinite "
                     f"(unbounded, e.g. an NPMP latent); got low={low}, high={high}")


def policy_weights(acting_weights: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
    """The policy's parameters of ``Learner.policy_state_dict()`` (without the critic torso's)."""
    return {k: v for k, v in acting_weights.items() if not k.startswith(CRITIC_TORSO)}


class ActionScaler:
    """Maps policy actions to a Box: bounded boxes get clip(a, -1, 1) rescaled to the bounds,
    unbounded ones the action unchanged."""

    def __init__(self, space: gym.spaces.Box) -> None:
        self.bounded = is_bounded(space)
        self.low = space.low.astype(np.float32)
        self.high = space.high.astype(np.float32)

    def to_env(self, action: np.ndarray) -> np.ndarray:
        if not self.bounded:
            return np.asarray(action, np.float32)
        a = np.clip(action, -1.0, 1.0)
        return self.low + 0.5 * (a + 1.0) * (self.high - self.low)


@dataclass
class ActorOutput:
    action: np.ndarray  # [B, A] raw sample (what the replay stores).
    env_action: np.ndarray  # [B, A] clipped and rescaled to bounded boxes, else ``action``.
    log_prob: np.ndarray  # [B] log mu(a | h) of the behaviour policy.
    state: RecurrentState  # Next recurrent state (the policy's, then the critic torso's).
    mean: np.ndarray  # [B, A] the policy's mean (the deterministic action).
    std: np.ndarray  # [B, A] the policy's standard deviation.


class Actor:
    """Samples actions for ``num_agents`` agents, carrying their recurrent states."""

    def __init__(
        self,
        observation_space: gym.Space,
        action_space: gym.spaces.Box,
        config: MPOConfig,
        seed: int = 0,
    ) -> None:
        self.scaler = ActionScaler(action_space)
        self.policy = PolicyNetwork(observation_space, int(np.prod(action_space.shape)), config,
                                    bounded=self.scaler.bounded)
        self.policy.eval()
        self.critic_torso = RecurrentTorso(observation_space, config) if config.use_lstm else None
        self._policy_state_size = len(self.policy.initial_state(1))
        self.generator = torch.Generator().manual_seed(seed)

    def load_policy(self, state_dict: dict[str, torch.Tensor]) -> None:
        """``Learner.policy_state_dict()``: the policy's parameters and, for recurrent
        networks, the critic torso's under ``critic_torso.``."""
        torso = {k[len(CRITIC_TORSO):]: v for k, v in state_dict.items()
                 if k.startswith(CRITIC_TORSO)}
        self.policy.load_state_dict(policy_weights(state_dict))
        if self.critic_torso is not None:
            if not torso:
                raise ValueError("a recurrent actor needs the critic torso's weights "
                                 f"({CRITIC_TORSO}*) beside the policy's: pass "
                                 "Learner.policy_state_dict()")
            self.critic_torso.load_state_dict(torso)

    def initial_state(self, num_agents: int) -> RecurrentState:
        """Zero states: the policy's, then the critic torso's (empty when feed-forward)."""
        critic = self.critic_torso.initial_state(num_agents) if self.critic_torso else ()
        return self.policy.initial_state(num_agents) + critic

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
        k = self._policy_state_size
        mean, std, next_state = self.policy(obs, tuple(state[:k]))
        if self.critic_torso is not None:
            next_state = tuple(next_state) + tuple(self.critic_torso(obs, tuple(state[k:]))[1])
        mean, std = mean[0], std[0]
        if deterministic:
            action = mean
        else:
            action = mean + std * torch.randn(mean.shape, generator=self.generator)
        log_prob = gaussian_log_prob(action, mean, std)
        a = action.numpy()
        return ActorOutput(a, self.scaler.to_env(a), log_prob.numpy(), next_state,
                           mean.numpy(), std.numpy())
