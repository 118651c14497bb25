"""Diagonal Gaussians, their KL, and the KL to a mixture of (prior) Gaussians.

Appendix "Behaviour Shaping with Behaviour Priors": KL(p || sum_i beta_i q_i) has no closed
form; we estimate it by sampling from p, and provide the appendix's upper bound
``min_i KL(p || q_i) - log beta_i`` for checking.
"""

from __future__ import annotations

import math

import torch

_LOG_2PI = math.log(2.0 * math.pi)


def gaussian_log_prob(x: torch.Tensor, mean: torch.Tensor, std: torch.Tensor) -> torch.Tensor:
    """Log density of a diagonal Gaussian, summed over the last (action) dimension."""
    z = (x - mean) / std
    return (-0.5 * z.pow(2) - std.log() - 0.5 * _LOG_2PI).sum(-1)


def gaussian_kl(
    mean_p: torch.Tensor,
    std_p: torch.Tensor,
    mean_q: torch.Tensor,
    std_q: torch.Tensor,
    per_dim: bool = False,
) -> torch.Tensor:
    """KL(N(mean_p, std_p) || N(mean_q, std_q)) for diagonal Gaussians.

    Returns per-dimension values (last axis kept) when ``per_dim`` else their sum.
    """
    var_ratio = (std_p / std_q).pow(2)
    kl = 0.5 * (var_ratio + ((mean_p - mean_q) / std_q).pow(2) - 1.0 - var_ratio.log())
    return kl if per_dim else kl.sum(-1)


def sample_gaussian(
    mean: torch.Tensor, std: torch.Tensor, num_samples: int | None = None,
    generator: torch.Generator | None = None,
) -> torch.Tensor:
    """Reparameterised samples; with ``num_samples`` a leading sample axis is added."""
    shape = mean.shape if num_samples is None else (num_samples, *mean.shape)
    eps = torch.randn(shape, dtype=mean.dtype, device=mean.device, generator=generator)
    return mean + std * eps


def mixture_log_prob(
    x: torch.Tensor,
    means: torch.Tensor,
    stds: torch.Tensor,
    weights: torch.Tensor,
) -> torch.Tensor:
    """log sum_i beta_i N(x; mean_i, std_i).

    ``means``/``stds`` have a leading component axis K that broadcasts against ``x`` (i.e. shape
    ``(K, *x.shape)``); ``weights`` has shape ``(K,)`` and sums to one.
    """
    comp = gaussian_log_prob(x.unsqueeze(0), means, stds)  # (K, ...)
    log_w = weights.log().reshape(-1, *([1] * (comp.dim() - 1)))
    return torch.logsumexp(comp + log_w, dim=0)


def mixture_kl_estimate(
    mean: torch.Tensor,
    std: torch.Tensor,
    prior_means: torch.Tensor,
    prior_stds: torch.Tensor,
    weights: torch.Tensor,
    num_samples: int,
    generator: torch.Generator | None = None,
) -> torch.Tensor:
    """Monte-Carlo KL(N(mean, std) || sum_i beta_i N(mean_i, std_i)), differentiable in p.

    Uses reparameterised samples from p so gradients flow to ``mean``/``std``
    (Sec. 3.4, Eq. behaviourPriorKLLoss). For a single prior the analytic ``gaussian_kl`` is
    exact and is used by callers instead.
    """
    x = sample_gaussian(mean, std, num_samples, generator)  # (N, ..., A)
    log_p = gaussian_log_prob(x, mean, std)
    log_m = mixture_log_prob(x, prior_means.unsqueeze(1), prior_stds.unsqueeze(1), weights)
    return (log_p - log_m).mean(0)


def mixture_kl_upper_bound(
    mean: torch.Tensor,
    std: torch.Tensor,
    prior_means: torch.Tensor,
    prior_stds: torch.Tensor,
    weights: torch.Tensor,
) -> torch.Tensor:
    """Appendix bound: KL(p || sum_i beta_i q_i) <= min_i (KL(p || q_i) - log beta_i)."""
    kls = gaussian_kl(mean.unsqueeze(0), std.unsqueeze(0), prior_means, prior_stds)
    log_w = weights.log().reshape(-1, *([1] * (kls.dim() - 1)))
    return (kls - log_w).min(0).values
