"""Learning: one MPO update from a batch of replayed sequences (appendix MPO).

Per update, on sequences ``[B, burn_in + T + 1]``:

1. Burn-in (no gradient) warms every LSTM state from the state stored with the sequence: the
   actor's policy state and the critic torso's, which the actor unrolls too (R2D2; replays
   without it start the critics from zeros).
2. Policy evaluation: Retrace targets per reward channel from the target critic and target
   policy; squared-error loss summed over channels (appendix MPO "Policy Evaluation").
3. Policy improvement: E-step on N actions sampled from the target policy, scored with
   ``sum_l alpha_l Q_l`` of the target critic; decoupled M-step (``losses.mpo_policy_loss``).
4. Optional prior regulariser ``lambda * KL(pi || sum_i beta_i mu_i)`` (Sec. 3.4).
5. Adam steps with gradient clipping; target networks copied every ``target_update_period``
   learner steps (or Polyak averaged).
"""

from __future__ import annotations

import copy
from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from torch import nn

from baselines.mpo.actor import CRITIC_TORSO, is_bounded
from baselines.mpo.config import MPOConfig
from baselines.mpo.distributions import gaussian_log_prob
from baselines.mpo.losses import DualVariables, masked_mean, mpo_policy_loss
from baselines.mpo.networks import CriticNetwork, Observation, PolicyNetwork, map_obs
from baselines.mpo.priors import PriorPolicy, normalised_prior_weights, prior_kl
from baselines.mpo.retrace import retrace_targets


def batch_to_time_major(batch: dict[str, np.ndarray]) -> dict[str, Any]:
    """Replay batch ``[B, L, ...]`` -> tensors ``[L, B, ...]``; observations grouped."""
    out: dict[str, Any] = {}
    obs: dict[str, torch.Tensor] = {}
    for k, v in batch.items():
        t = torch.as_tensor(v, dtype=torch.float32)
        if k.startswith("state_"):
            out[k] = t
            continue
        t = t.transpose(0, 1)
        if k.startswith("obs/"):
            obs[k[4:]] = t
        else:
            out[k] = t
    if obs:
        out["obs"] = obs
    return out


def _adam(params: Any, lr: float) -> torch.optim.Adam:
    """Fused Adam (one kernel over all parameters; the same update as the foreach
    implementation up to float rounding), or foreach Adam where this torch has no fused CPU
    kernel (before torch 2.4)."""
    params = list(params)
    try:
        return torch.optim.Adam(params, lr=lr, fused=True)
    except RuntimeError:
        return torch.optim.Adam(params, lr=lr, foreach=True)


def _slice(obs: Observation, start: int, stop: int) -> Observation:
    return map_obs(obs, lambda x: x[start:stop])


class Learner:
    """Owns online/target policy and critic, the MPO duals and the optimisers."""

    def __init__(
        self,
        observation_space: gym.Space,
        action_space: gym.spaces.Box,
        config: MPOConfig,
        priors: Sequence[PriorPolicy] = (),
    ) -> None:
        self.config = config
        action_dim = int(np.prod(action_space.shape))
        self.bounded = is_bounded(action_space)
        self.policy = PolicyNetwork(observation_space, action_dim, config, bounded=self.bounded)
        self.critic = CriticNetwork(observation_space, action_dim, config, bounded=self.bounded)
        self.target_policy = copy.deepcopy(self.policy).requires_grad_(False)
        self.target_critic = copy.deepcopy(self.critic).requires_grad_(False)
        self.duals = DualVariables(action_dim, config)
        self.policy_opt = _adam(self.policy.parameters(), config.policy_lr)
        self.critic_opt = _adam(self.critic.parameters(), config.critic_lr)
        self.dual_opt = _adam(self.duals.parameters(), config.dual_lr)
        self.priors = list(priors)
        self.prior_weights = None
        self.set_hyperparameters(config)  # alphas, gammas, prior weights
        self.num_steps = 0

    def set_hyperparameters(self, config: MPOConfig) -> None:
        """Applies the ``theta^h`` part of ``config`` (a PBT step): each channel's alpha and
        gamma, the prior weights beta, lambda and the optimisers' learning rates. The
        networks must match it (same channels, sizes); only these values may change."""
        if [c.name for c in config.channels] != [c.name for c in self.config.channels]:
            raise ValueError(f"reward channels {[c.name for c in config.channels]} differ from "
                             f"the learner's {[c.name for c in self.config.channels]}")
        self.config = config
        self.alphas = torch.tensor([c.alpha for c in config.channels], dtype=torch.float32)
        self.gammas = torch.tensor([c.gamma for c in config.channels], dtype=torch.float32)
        if self.priors:
            self.prior_weights = normalised_prior_weights(len(self.priors), config.prior_weights)
        for opt, lr in ((self.policy_opt, config.policy_lr), (self.critic_opt, config.critic_lr)):
            for group in opt.param_groups:
                group["lr"] = lr

    def policy_state_dict(self) -> dict[str, torch.Tensor]:
        """Parameters for ``Actor.load_policy``: the policy's and, for recurrent networks, the
        critic torso's (prefixed ``critic_torso.``), whose state the actor carries for the
        replay (R2D2's stored state)."""
        weights = {k: v.detach().clone() for k, v in self.policy.state_dict().items()}
        if self.config.use_lstm:
            weights.update({CRITIC_TORSO + k: v.detach().clone()
                            for k, v in self.critic.torso.state_dict().items()})
        return weights

    def step(self, batch: dict[str, np.ndarray]) -> dict[str, float]:
        """One gradient update on a replay batch; returns scalar diagnostics."""
        cfg = self.config
        data = batch_to_time_major(batch)
        obs = data["obs"]
        k, steps = cfg.burn_in, cfg.sequence_length
        bsz = data["action"].shape[1]
        n_policy = len(self.policy.initial_state(1))
        policy_state = tuple(data[f"state_{i}"] for i in range(n_policy))
        # The critic's stored state follows the policy's (Actor); replays written before the
        # critic's state was stored start it from zeros.
        n_critic = len(self.critic.initial_state(1))
        critic_state = (tuple(data[f"state_{n_policy + i}"] for i in range(n_critic))
                        if f"state_{n_policy}" in data else self.critic.initial_state(bsz))

        # 1. Burn-in.
        with torch.no_grad():
            online_p_state, target_p_state = policy_state, policy_state
            online_c_state, target_c_state = critic_state, critic_state
            if k > 0:
                burn = _slice(obs, 0, k)
                online_p_state = self.policy(burn, policy_state)[2]
                target_p_state = self.target_policy(burn, policy_state)[2]
                online_c_state = self.critic.embed(burn, critic_state)[1]
                target_c_state = self.target_critic.embed(burn, critic_state)[1]
        rest = _slice(obs, k, k + steps + 1)
        actions = data["action"][k:]
        log_mu = data["log_prob"][k:]
        rewards, discounts = data["reward"][k : k + steps], data["discount"][k : k + steps]
        valid = data["valid"][k:]
        mask = valid[:steps]

        # 2. Retrace targets from the target networks.
        with torch.no_grad():
            t_mean, t_std, _ = self.target_policy(rest, target_p_state)  # [T+1, B, A]
            t_emb, _ = self.target_critic.embed(rest, target_c_state)
            noise = torch.randn((cfg.num_samples, *t_mean.shape))
            sampled = t_mean + t_std * noise  # [N, T+1, B, A]
            # One critic call for the replayed and the N sampled actions: [N+1, T+1, B, M].
            q_all = self.target_critic.q(t_emb, torch.cat([actions.unsqueeze(0), sampled]))
            q_taken, q_sampled = q_all[0], q_all[1:]
            log_rhos = gaussian_log_prob(actions, t_mean, t_std) - log_mu
            targets = retrace_targets(
                rewards, discounts, self.gammas, q_taken, q_sampled.mean(0), log_rhos, valid,
                cfg.retrace_lambda,
            )

        emb, _ = self.critic.embed(_slice(rest, 0, steps), online_c_state)
        q = self.critic.q(emb, actions[:steps])  # [T, B, M]
        critic_loss = 0.5 * masked_mean((targets - q).pow(2).sum(-1), mask)

        # 3. E-step + M-step.
        mean, std, _ = self.policy(_slice(rest, 0, steps), online_p_state)
        q_improve = (q_sampled[:, :steps] * self.alphas).sum(-1)  # [N, T, B]
        policy_out = mpo_policy_loss(
            mean, std, t_mean[:steps], t_std[:steps], sampled[:, :steps], q_improve,
            self.duals, cfg, mask, bounded=self.bounded,
        )
        loss = critic_loss + policy_out.loss

        # 4. Prior KL regulariser.
        stats = dict(policy_out.stats)
        if self.priors and cfg.prior_kl_lambda > 0:
            with torch.no_grad():
                params = [tuple(x[k : k + steps] for x in prior(obs)) for prior in self.priors]
            kl = prior_kl(mean, std, params, self.prior_weights, cfg.prior_kl_samples)
            kl = masked_mean(kl, mask)
            loss = loss + cfg.prior_kl_lambda * kl
            stats["prior_kl"] = kl.item()

        # 5. Optimise.
        for opt in (self.policy_opt, self.critic_opt, self.dual_opt):
            opt.zero_grad(set_to_none=True)
        loss.backward()
        nn.utils.clip_grad_norm_(self.policy.parameters(), cfg.grad_norm_clip, foreach=True)
        nn.utils.clip_grad_norm_(self.critic.parameters(), cfg.grad_norm_clip, foreach=True)
        for opt in (self.policy_opt, self.critic_opt, self.dual_opt):
            opt.step()
        self.duals.clamp_()
        self.num_steps += 1
        self._update_targets()

        stats["critic_loss"] = critic_loss.item()
        for i, ch in enumerate(cfg.channels):
            stats[f"q/{ch.name}"] = masked_mean(q[..., i].detach(), mask).item()
        return stats

    @torch.no_grad()
    def _update_targets(self) -> None:
        cfg = self.config
        pairs = ((self.policy, self.target_policy), (self.critic, self.target_critic))
        if cfg.target_update_tau is not None:
            for online, target in pairs:
                for p, tp in zip(online.parameters(), target.parameters(), strict=True):
                    tp.lerp_(p, cfg.target_update_tau)
        elif self.num_steps % cfg.target_update_period == 0:
            for online, target in pairs:
                target.load_state_dict(online.state_dict())

    def state_dict(self) -> dict[str, Any]:
        return {
            "policy": self.policy.state_dict(),
            "critic": self.critic.state_dict(),
            "target_policy": self.target_policy.state_dict(),
            "target_critic": self.target_critic.state_dict(),
            "duals": self.duals.state_dict(),
            "policy_opt": self.policy_opt.state_dict(),
            "critic_opt": self.critic_opt.state_dict(),
            "dual_opt": self.dual_opt.state_dict(),
            "num_steps": self.num_steps,
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        for name in ("policy", "critic", "target_policy", "target_critic", "duals",
                     "policy_opt", "critic_opt", "dual_opt"):
            getattr(self, name).load_state_dict(state[name])
        self.num_steps = int(state["num_steps"])
