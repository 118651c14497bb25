"""Retrace targets for several reward channels (Munos et al. 2016; appendix MPO "Policy
Evaluation").

For every channel l with discount gamma_l, on a replayed sequence x_0, a_0, ..., x_T:

    Q^ret_t = r_t + gamma_l d_t [ V(x_{t+1}) + c_{t+1} (Q^ret_{t+1} - Q(x_{t+1}, a_{t+1})) ],
    c_s = lambda * min(1, pi(a_s | x_s) / mu(a_s | x_s)),

with V(x) = E_{a ~ pi} Q(x, a) from the target networks, d_t = 0 at termination, and no trace
beyond the last transition of the sequence (Q^ret_{T-1} = r + gamma d V(x_T)).
"""

from __future__ import annotations

import torch


def retrace_targets(
    rewards: torch.Tensor,
    discounts: torch.Tensor,
    gammas: torch.Tensor,
    q_taken: torch.Tensor,
    values: torch.Tensor,
    log_rhos: torch.Tensor,
    valid: torch.Tensor,
    lambda_: float,
) -> torch.Tensor:
    """Computes Retrace targets, time-major.

    Args:
      rewards: ``[T, B, M]`` reward of transition t for each of M channels.
      discounts: ``[T, B]`` environment continuation d_t (0 on termination or padding).
      gammas: ``[M]`` per-channel discounts gamma_l.
      q_taken: ``[T+1, B, M]`` target-critic Q(x_t, a_t) at the replayed actions.
      values: ``[T+1, B, M]`` target-critic estimate of E_pi Q(x_t, .).
      log_rhos: ``[T+1, B]`` log pi(a_t|x_t) - log mu(a_t|x_t) (target vs behaviour policy).
      valid: ``[T+1, B]`` 1 where step t is a real transition (it has a reward and successor).
        Traces are cut where it is 0, e.g. at the appended final observation of an episode.
      lambda_: trace decay.

    Returns:
      ``[T, B, M]`` targets (no gradient).
    """
    with torch.no_grad():
        steps = rewards.shape[0]
        c = lambda_ * torch.clamp(log_rhos.exp(), max=1.0) * valid  # [T+1, B]
        target = values[steps]  # Bootstrap at x_T, no trace beyond the sequence.
        targets = []
        for t in range(steps - 1, -1, -1):
            if t == steps - 1:
                correction = torch.zeros_like(target)
            else:
                correction = c[t + 1].unsqueeze(-1) * (target - q_taken[t + 1])
            target = rewards[t] + gammas * discounts[t].unsqueeze(-1) * (
                values[t + 1] + correction
            )
            targets.append(target)
        return torch.stack(targets[::-1], dim=0)
