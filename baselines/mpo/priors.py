"""Fixed behaviour priors and the prior-KL regulariser (Sec. 3.4, Eq. behaviourPriorKLLoss).

    L_priors = E[ sum_t KL(pi(.|h_t) || sum_i beta_i mu_i(.|h~_t)) ]

and the learner minimises ``-J + lambda * L_priors`` (Eq. "objective"). A prior is any callable
mapping a time-major observation sequence ``[T, B, ...]`` (tensor or dict of tensors) to
Gaussian parameters ``(mean, std)`` of shape ``[T, B, A]`` in the policy's (unbounded) action
space. Recurrent priors unroll over the sequence themselves; priors are never trained.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol

import torch

from baselines.mpo.distributions import gaussian_kl, mixture_kl_estimate

Observation = torch.Tensor | dict[str, torch.Tensor]


class PriorPolicy(Protocol):
    def __call__(self, observations: Observation) -> tuple[torch.Tensor, torch.Tensor]: ...


def normalised_prior_weights(num_priors: int, weights: Sequence[float]) -> torch.Tensor:
    """beta_i >= 0 summing to one (uniform when ``weights`` is empty)."""
    if not weights:
        return torch.full((num_priors,), 1.0 / num_priors)
    if len(weights) != num_priors:
        raise ValueError(f"{len(weights)} prior weights for {num_priors} priors")
    w = torch.as_tensor(weights, dtype=torch.float32)
    if w.sum() <= 0:
        raise ValueError("prior weights must not all be zero")
    return w / w.sum()


def prior_kl(
    mean: torch.Tensor,
    std: torch.Tensor,
    priors: Sequence[tuple[torch.Tensor, torch.Tensor]],
    weights: torch.Tensor,
    num_samples: int,
) -> torch.Tensor:
    """KL(pi || sum_i beta_i mu_i) per state ``[...]``, differentiable in (mean, std).

    Exact for a single prior; a reparameterised Monte-Carlo estimate for a mixture.
    Components with beta_i = 0 are dropped.
    """
    keep = [i for i in range(len(priors)) if weights[i] > 0]
    if len(keep) == 1:
        pm, ps = priors[keep[0]]
        return gaussian_kl(mean, std, pm.detach(), ps.detach())
    means = torch.stack([priors[i][0].detach() for i in keep])
    stds = torch.stack([priors[i][1].detach() for i in keep])
    w = weights[keep] / weights[keep].sum()
    return mixture_kl_estimate(mean, std, means, stds, w, num_samples)
