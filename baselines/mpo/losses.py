"""MPO policy-improvement losses (Abdolmaleki et al. 2018; appendix MPO "Policy Improvement").

E-step: for each state, sampled actions a_j ~ pi_old get weights
``w_j = softmax_j(Q(s, a_j) / eta)``; the temperature eta minimises the dual
``g(eta) = eta * epsilon + eta * log mean_j exp(Q(s, a_j) / eta)``, so that
KL(q || pi_old) ~= epsilon.

M-step: weighted maximum likelihood of the parametric diagonal Gaussian with decoupled trust
regions on the mean and the stddev (KL(pi_old || pi) <= epsilon_mean / epsilon_stddev), enforced
with Lagrange multipliers alpha_mean / alpha_stddev optimised by gradient descent on
``alpha * (epsilon - KL)`` (the policy sees ``stopgrad(alpha) * KL``).

Multipliers are stored as unconstrained parameters mapped through softplus, as in Acme.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch
import torch.nn.functional as F
from torch import nn

from baselines.mpo.config import MPOConfig
from baselines.mpo.distributions import gaussian_kl, gaussian_log_prob

_EPS = 1e-8
_MIN_PARAM = -18.0


def inverse_softplus(x: float) -> float:
    """y such that softplus(y) == x (stable for large x)."""
    return x + math.log(-math.expm1(-x))


def masked_mean(x: torch.Tensor, mask: torch.Tensor | None) -> torch.Tensor:
    """Mean of ``x`` over the positions where ``mask`` is 1 (all positions if None)."""
    if mask is None:
        return x.mean()
    return (x * mask).sum() / mask.sum().clamp(min=1.0)


class DualVariables(nn.Module):
    """Temperature(s) and KL Lagrange multipliers of MPO, positive via softplus."""

    def __init__(self, action_dim: int, config: MPOConfig) -> None:
        super().__init__()
        n = action_dim if config.per_dim_constraining else 1

        def param(value: float, shape: tuple[int, ...]) -> nn.Parameter:
            return nn.Parameter(torch.full(shape, inverse_softplus(value)))

        self.log_temperature = param(config.init_temperature, ())
        self.log_alpha_mean = param(config.init_alpha_mean, (n,))
        self.log_alpha_stddev = param(config.init_alpha_stddev, (n,))
        self.log_penalty_temperature = param(config.init_temperature, ())

    @property
    def temperature(self) -> torch.Tensor:
        return F.softplus(self.log_temperature) + _EPS

    @property
    def penalty_temperature(self) -> torch.Tensor:
        return F.softplus(self.log_penalty_temperature) + _EPS

    @property
    def alpha_mean(self) -> torch.Tensor:
        return F.softplus(self.log_alpha_mean) + _EPS

    @property
    def alpha_stddev(self) -> torch.Tensor:
        return F.softplus(self.log_alpha_stddev) + _EPS

    @torch.no_grad()
    def clamp_(self) -> None:
        """Keep the unconstrained parameters in a numerically safe range (as Acme does)."""
        for p in self.parameters():
            p.clamp_(min=_MIN_PARAM)


def e_step(
    q_values: torch.Tensor, epsilon: float, temperature: torch.Tensor,
    mask: torch.Tensor | None = None,
) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """Non-parametric improved policy as sample weights, and the temperature dual loss.

    Args:
      q_values: ``[N, ...]`` Q of N sampled actions per state (the sample axis first).
      epsilon: E-step KL bound.
      temperature: eta (scalar tensor with gradient).
      mask: ``[...]`` valid states.

    Returns:
      weights ``[N, ...]`` (detached, sum to 1 over N), the dual loss
      ``eta * epsilon + eta * mean_s(logsumexp_j(Q/eta) - log N)``, and the mean
      KL(q || uniform over samples) for diagnostics.
    """
    tempered = q_values.detach() / temperature
    weights = torch.softmax(tempered, dim=0).detach()
    log_num = math.log(q_values.shape[0])
    log_normaliser = torch.logsumexp(tempered, dim=0) - log_num
    loss = temperature * epsilon + temperature * masked_mean(log_normaliser, mask)
    kl = (weights * (weights.clamp(min=1e-30).log() + log_num)).sum(0)
    return weights, loss, masked_mean(kl, mask).detach()


@dataclass
class PolicyLossOutput:
    loss: torch.Tensor  # Policy + dual loss to minimise.
    stats: dict[str, float]


def mpo_policy_loss(
    online_mean: torch.Tensor,
    online_std: torch.Tensor,
    target_mean: torch.Tensor,
    target_std: torch.Tensor,
    actions: torch.Tensor,
    q_values: torch.Tensor,
    duals: DualVariables,
    config: MPOConfig,
    mask: torch.Tensor | None = None,
    bounded: bool = True,
) -> PolicyLossOutput:
    """E-step + decoupled M-step loss.

    Args:
      online_mean, online_std: ``[..., A]`` parameters of the policy being fitted.
      target_mean, target_std: ``[..., A]`` pi_old (target network), which sampled ``actions``.
      actions: ``[N, ..., A]`` samples from pi_old, in the unbounded action space.
      q_values: ``[N, ...]`` combined critic value sum_l alpha_l Q_l at those samples.
      mask: ``[...]`` valid states.
      bounded: whether the action space is a bounded Box; the out-of-bounds penalty
        (``config.action_penalization``) only applies then.
    """
    weights, temperature_loss, kl_q = e_step(q_values, config.epsilon, duals.temperature, mask)
    all_weights = [weights]
    dual_loss = temperature_loss
    stats: dict[str, float] = {"kl_q": kl_q.item(), "temperature": duals.temperature.item()}

    if config.action_penalization and bounded:
        # MO-MPO style extra objective: distance of the action outside [-1, 1].
        penalty = -torch.linalg.vector_norm(actions - actions.clamp(-1.0, 1.0), dim=-1)
        w_pen, pen_loss, _ = e_step(
            penalty, config.epsilon_penalty, duals.penalty_temperature, mask)
        all_weights.append(w_pen)
        dual_loss = dual_loss + pen_loss

    # Decoupled distributions: one moves only the mean, the other only the stddev.
    target_mean, target_std = target_mean.detach(), target_std.detach()
    logp_mean = gaussian_log_prob(actions, online_mean, target_std)  # Fixed stddev.
    logp_std = gaussian_log_prob(actions, target_mean, online_std)  # Fixed mean.
    w = torch.stack(all_weights).sum(0)
    loss_mean = masked_mean(-(w * logp_mean).sum(0), mask)
    loss_std = masked_mean(-(w * logp_std).sum(0), mask)

    per_dim = config.per_dim_constraining
    kl_mean = gaussian_kl(target_mean, target_std, online_mean, target_std, per_dim=per_dim)
    kl_std = gaussian_kl(target_mean, target_std, target_mean, online_std, per_dim=per_dim)
    if not per_dim:
        kl_mean, kl_std = kl_mean.unsqueeze(-1), kl_std.unsqueeze(-1)
    mean_kl_mean = _masked_mean_last(kl_mean, mask)  # [n]
    mean_kl_std = _masked_mean_last(kl_std, mask)
    alpha_mean, alpha_std = duals.alpha_mean, duals.alpha_stddev
    # Policy: stopgrad(alpha) * KL.  Multipliers: alpha * (epsilon - stopgrad(KL)).
    loss_kl = (alpha_mean.detach() * mean_kl_mean).sum() + (alpha_std.detach() * mean_kl_std).sum()
    loss_alpha = (alpha_mean * (config.epsilon_mean - mean_kl_mean.detach())).sum() + (
        alpha_std * (config.epsilon_stddev - mean_kl_std.detach())
    ).sum()

    loss = loss_mean + loss_std + loss_kl + loss_alpha + dual_loss
    stats.update(
        loss_policy_mean=loss_mean.item(),
        loss_policy_std=loss_std.item(),
        kl_mean=mean_kl_mean.sum().item(),
        kl_std=mean_kl_std.sum().item(),
        alpha_mean=alpha_mean.mean().item(),
        alpha_std=alpha_std.mean().item(),
    )
    return PolicyLossOutput(loss=loss, stats=stats)


def _masked_mean_last(x: torch.Tensor, mask: torch.Tensor | None) -> torch.Tensor:
    """Mean over all but the last axis of ``x [..., n]`` at valid positions."""
    if mask is None:
        return x.reshape(-1, x.shape[-1]).mean(0)
    m = mask.unsqueeze(-1)
    return (x * m).reshape(-1, x.shape[-1]).sum(0) / mask.sum().clamp(min=1.0)
