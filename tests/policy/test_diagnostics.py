"""``baselines.policy.diagnostics``: a policy's means inside the box or pinned beyond it."""

from __future__ import annotations

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from baselines.mpo.networks import PolicyNetwork  # noqa: E402
from baselines.policy import export_policy, load_policy  # noqa: E402
from baselines.policy.diagnostics import mean_statistics  # noqa: E402
from baselines.stage3.config import tiny  # noqa: E402
from baselines.stage3.train import make_env, mpo_config  # noqa: E402


def _boxhead_policy(tmp_path, pinned_at: float | None):
    """An untrained BoxHead policy with its weights spread, or one whose mean layer outputs
    ``pinned_at`` in every state."""
    cfg = tiny(walker="boxhead", team_size=1)
    env = make_env(cfg.to_dict())
    space = env.observation_space("home_0")
    torch.manual_seed(0)
    net = PolicyNetwork(space, 3, mpo_config(cfg, space))
    with torch.no_grad():
        if pinned_at is None:
            for p in net.parameters():
                p.add_(0.5 * torch.randn_like(p))
        else:
            net.mean.weight.zero_()
            net.mean.bias.fill_(pinned_at)
    return load_policy(export_policy(tmp_path / "p", net, env.action_space("home_0"),
                                     walker="boxhead")), env


def test_a_pinned_mean_is_outside_in_every_state_and_does_not_vary(tmp_path) -> None:
    policy, env = _boxhead_policy(tmp_path, pinned_at=-2.5)
    stats = mean_statistics(policy, env, steps=20, matches=2)
    assert stats["outside"] == [1.0, 1.0, 1.0]
    np.testing.assert_allclose(stats["std"], 0.0, atol=1e-6)
    np.testing.assert_allclose(stats["mean"], -2.5, atol=1e-6)


def test_a_state_dependent_policy_has_spread_and_the_run_is_seeded(tmp_path) -> None:
    policy, env = _boxhead_policy(tmp_path, pinned_at=None)
    stats = mean_statistics(policy, env, steps=20, matches=2, seed=3)
    assert all(s > 0.01 for s in stats["std"])
    assert all(0.0 <= s <= 1.0 for s in stats["outside"])
    assert mean_statistics(policy, env, steps=20, matches=2, seed=3) == stats
    assert mean_statistics(policy, env, steps=20, matches=2, seed=5) != stats
    for bad in ({"steps": 1}, {"matches": 0}):
        with pytest.raises(ValueError, match="steps >= 2 .* and matches >= 1 needed"):
            mean_statistics(policy, env, **bad)
