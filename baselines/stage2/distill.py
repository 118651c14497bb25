"""Distilling the best drill expert into a drill prior (paper Sec. 3.3, Eq. "Drill:Distillation").

    min_prior  E[ sum_t KL( expert(.|h_t) || prior(.|h~_t) ) ]

in the latent motor-intention space (the raw Gaussian action space for BoxHead): states come
from episodes of the expert acting (its sampled actions), the expert's Gaussian at each state
is the target, and the prior sees only the reduced observation of ``drills.PriorObservation``.
Both are diagonal Gaussians, so the KL is analytic. Simplification: the prior is feed-forward
(``o~_t`` rather than the history ``h~_t``), as are the experts of the presets here.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import gymnasium as gym
import numpy as np
import torch

from baselines.mpo.config import MPOConfig
from baselines.mpo.distributions import gaussian_kl
from baselines.mpo.networks import PolicyNetwork
from baselines.mpo.train import Trainer
from baselines.stage2.config import DistillConfig


@dataclass
class DistillData:
    """Per visited state: the prior's reduced observation and the expert's Gaussian."""

    observations: dict[str, np.ndarray]  # key -> [N, ...]
    mean: np.ndarray  # [N, A]
    std: np.ndarray  # [N, A]

    def __len__(self) -> int:
        return len(self.mean)


def collect(expert: Trainer, env: gym.Env, keys: Sequence[str], episodes: int,
            seed: int) -> DistillData:
    """Runs the expert (sampling actions) and records (o~_t, expert mean, expert std)."""
    obs_rows: dict[str, list[np.ndarray]] = {k: [] for k in keys}
    means, stds = [], []
    actor = expert.actor
    for e in range(episodes):
        obs, _ = env.reset(seed=seed + e)
        state, done = actor.initial_state(1), False
        while not done:
            out = actor.act({k: v[None] for k, v in obs.items()}, state)
            for k in keys:
                obs_rows[k].append(np.asarray(obs[k], np.float32))
            means.append(out.mean[0])
            stds.append(out.std[0])
            state = out.state
            obs, _, terminated, truncated, _ = env.step(out.env_action[0])
            done = terminated or truncated
    return DistillData({k: np.stack(v) for k, v in obs_rows.items()}, np.stack(means),
                       np.stack(stds))


def prior_network(space: gym.spaces.Dict, action_size: int, bounded: bool,
                  config: DistillConfig) -> PolicyNetwork:
    """The prior's network: the MPO Gaussian policy (feed-forward) on the reduced space."""
    cfg = MPOConfig(use_lstm=False, encoder_sizes=tuple(config.encoder_sizes),
                    policy_head_sizes=tuple(config.head_sizes))
    return PolicyNetwork(space, action_size, cfg, bounded=bounded)


def distillation_loss(prior: PolicyNetwork, data: DistillData,
                      index: np.ndarray | None = None) -> torch.Tensor:
    """Mean over states of KL(expert || prior), summed over action dimensions."""
    sel = slice(None) if index is None else index
    obs = {k: torch.as_tensor(v[sel])[None] for k, v in data.observations.items()}
    mean, std, _ = prior(obs, ())
    target_mean = torch.as_tensor(data.mean[sel])[None]
    target_std = torch.as_tensor(data.std[sel])[None]
    return gaussian_kl(target_mean, target_std, mean, std).mean()


def distill(data: DistillData, space: gym.spaces.Dict, bounded: bool,
            config: DistillConfig) -> tuple[PolicyNetwork, float, list[float]]:
    """Trains one prior per seed; returns (best prior, its loss, every seed's final loss)."""
    best, best_loss, losses = None, float("inf"), []
    action_size = data.mean.shape[1]
    for seed in config.seeds:
        torch.manual_seed(seed)
        rng = np.random.default_rng(seed)
        prior = prior_network(space, action_size, bounded, config)
        opt = torch.optim.Adam(prior.parameters(), lr=config.lr)
        for _ in range(config.steps):
            index = rng.integers(0, len(data), size=min(config.batch_size, len(data)))
            loss = distillation_loss(prior, data, index)
            opt.zero_grad(set_to_none=True)
            loss.backward()
            opt.step()
        with torch.no_grad():
            final = float(distillation_loss(prior, data))
        losses.append(final)
        if final < best_loss:
            best, best_loss = prior, final
    return best, best_loss, losses
