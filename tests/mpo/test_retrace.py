"""Retrace targets against hand-computed values (Munos et al. 2016)."""

from __future__ import annotations

import pytest
import torch

from baselines.mpo.retrace import retrace_targets


def _example(discounts=(1.0, 1.0, 1.0), valid=(1.0, 1.0, 1.0, 0.0)) -> torch.Tensor:
    # T = 3, B = 1; channel 0 has gamma 0.9, channel 1 gamma 0 (target = reward).
    rewards = torch.tensor([1.0, 2.0, 3.0]).reshape(3, 1, 1).expand(3, 1, 2)
    q_taken = torch.tensor([0.5, 1.0, 1.5, 2.0]).reshape(4, 1, 1).expand(4, 1, 2)
    values = torch.tensor([0.4, 0.8, 1.2, 1.6]).reshape(4, 1, 1).expand(4, 1, 2)
    # pi/mu = 2 at t=1 (truncated to 1) and 0.5 at t=2.
    log_rhos = torch.log(torch.tensor([1.0, 2.0, 0.5, 1.0])).reshape(4, 1)
    return retrace_targets(
        rewards, torch.tensor(discounts).reshape(3, 1), torch.tensor([0.9, 0.0]), q_taken,
        values, log_rhos, torch.tensor(valid).reshape(4, 1), lambda_=0.9,
    )


def test_retrace_hand_computed_with_truncated_importance_weights() -> None:
    # c_1 = 0.9 * min(1, 2) = 0.9, c_2 = 0.9 * 0.5 = 0.45
    # G_2 = 3 + 0.9 * 1.6                          = 4.44
    # G_1 = 2 + 0.9 * (1.2 + 0.45 * (4.44 - 1.5))  = 4.2707
    # G_0 = 1 + 0.9 * (0.8 + 0.9 * (4.2707 - 1.0)) = 4.369267
    g = _example()
    assert g[:, 0, 0].tolist() == pytest.approx([4.369267, 4.2707, 4.44], abs=1e-5)
    assert g[:, 0, 1].tolist() == pytest.approx([1.0, 2.0, 3.0])


def test_retrace_termination_stops_bootstrap() -> None:
    # d_1 = 0: G_1 = 2, G_0 = 1 + 0.9 * (0.8 + 0.9 * (2 - 1)) = 2.53
    g = _example(discounts=(1.0, 0.0, 1.0))
    assert g[:2, 0, 0].tolist() == pytest.approx([2.53, 2.0], abs=1e-5)


def test_retrace_cuts_trace_at_invalid_step() -> None:
    # valid_2 = 0 (e.g. final observation): c_2 = 0, G_1 = 2 + 0.9 * 1.2 = 3.08,
    # G_0 = 1 + 0.9 * (0.8 + 0.9 * (3.08 - 1)) = 3.4048
    g = _example(valid=(1.0, 1.0, 0.0, 0.0))
    assert g[:2, 0, 0].tolist() == pytest.approx([3.4048, 3.08], abs=1e-5)


def test_retrace_on_policy_lambda_one_is_n_step_return() -> None:
    torch.manual_seed(0)
    steps, gamma = 5, 0.95
    rewards = torch.randn(steps, 2, 1)
    v = torch.randn(steps + 1, 2, 1)
    g = retrace_targets(rewards, torch.ones(steps, 2), torch.tensor([gamma]), v, v,
                        torch.zeros(steps + 1, 2), torch.ones(steps + 1, 2), lambda_=1.0)
    expected = sum(gamma**t * rewards[t] for t in range(steps)) + gamma**steps * v[steps]
    torch.testing.assert_close(g[0], expected)
