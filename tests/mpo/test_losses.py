"""E-step, temperature dual, M-step multipliers, Gaussian KL and the mixture-KL bound."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from baselines.mpo.config import MPOConfig
from baselines.mpo.distributions import (
    gaussian_kl,
    gaussian_log_prob,
    mixture_kl_estimate,
    mixture_kl_upper_bound,
    mixture_log_prob,
)
from baselines.mpo.losses import DualVariables, e_step, inverse_softplus, mpo_policy_loss


def test_e_step_weights_match_brute_force() -> None:
    torch.manual_seed(0)
    q = torch.randn(7, 3) * 5
    eta = torch.tensor(2.5)
    weights, _, kl = e_step(q, 0.1, eta)
    for s in range(3):
        unnorm = [math.exp(float(q[j, s]) / 2.5) for j in range(7)]
        expected = [u / sum(unnorm) for u in unnorm]
        np.testing.assert_allclose(weights[:, s].numpy(), expected, rtol=1e-5)
    brute_kl = np.mean([
        sum(w * math.log(w * 7) for w in weights[:, s].tolist()) for s in range(3)
    ])
    assert kl.item() == pytest.approx(brute_kl, rel=1e-5)


def test_temperature_dual_minimiser_satisfies_kl_bound() -> None:
    """argmin_eta g(eta) (grid search) makes KL(q || pi_old samples) == epsilon."""
    torch.manual_seed(1)
    q = torch.randn(50, 4) * 3
    eps = 0.2
    etas = torch.logspace(-2, 2, 4000)
    duals = torch.stack([e_step(q, eps, eta)[1] for eta in etas])
    best = etas[duals.argmin()]
    _, _, kl = e_step(q, eps, best)
    assert kl.item() == pytest.approx(eps, abs=5e-3)


@pytest.mark.parametrize("eta, direction", [(0.05, +1), (100.0, -1)])
def test_temperature_moves_as_constraint_requires(eta: float, direction: int) -> None:
    """KL(q||pi) > eps (eta too small) -> eta grows; KL < eps (eta too large) -> eta shrinks."""
    torch.manual_seed(2)
    q = torch.randn(20, 8) * 3
    eps = 0.1
    param = torch.nn.Parameter(torch.tensor(inverse_softplus(eta)))
    opt = torch.optim.SGD([param], lr=1e-2)
    temperature = torch.nn.functional.softplus(param)
    _, loss, kl = e_step(q, eps, temperature)
    assert (kl.item() > eps) == (direction > 0)
    loss.backward()
    opt.step()
    new_eta = torch.nn.functional.softplus(param).item()
    assert (new_eta - eta) * direction > 0


def _policy_loss(shift: float, config: MPOConfig) -> tuple[DualVariables, torch.Tensor]:
    torch.manual_seed(3)
    a_dim, batch, n = 2, 16, 10
    t_mean, t_std = torch.zeros(batch, a_dim), torch.full((batch, a_dim), 0.5)
    online_mean = (t_mean + shift).requires_grad_(True)
    online_std = (t_std * (1.0 + shift)).requires_grad_(True)
    actions = t_mean + t_std * torch.randn(n, batch, a_dim)
    q = -(actions - 0.3).pow(2).sum(-1)
    duals = DualVariables(a_dim, config)
    out = mpo_policy_loss(online_mean, online_std, t_mean, t_std, actions, q, duals, config)
    return duals, out.loss


@pytest.mark.parametrize("shift, direction", [(0.0, -1), (0.5, +1)])
def test_kl_multipliers_move_as_constraint_requires(shift: float, direction: int) -> None:
    """alpha grows when KL(pi_old||pi) exceeds epsilon_mean/stddev and shrinks when satisfied."""
    config = MPOConfig(init_alpha_mean=1.0, init_alpha_stddev=1.0, action_penalization=False,
                       epsilon_mean=0.1, epsilon_stddev=0.1)
    duals, loss = _policy_loss(shift, config)
    before = (duals.alpha_mean.detach().clone(), duals.alpha_stddev.detach().clone())
    opt = torch.optim.SGD(duals.parameters(), lr=0.1)
    loss.backward()
    opt.step()
    for old, new in zip(before, (duals.alpha_mean, duals.alpha_stddev), strict=True):
        assert torch.all((new.detach() - old) * direction > 0)


def test_m_step_without_trust_region_fits_weighted_samples() -> None:
    """Minimising the M-step moves the mean towards the E-step's weighted sample mean."""
    torch.manual_seed(4)
    cfg = MPOConfig(init_alpha_mean=1e-6, init_alpha_stddev=1e-6, action_penalization=False,
                    epsilon=1.0)
    t_mean, t_std = torch.zeros(1, 1), torch.ones(1, 1)
    actions = torch.randn(500, 1, 1)
    q = actions[..., 0] * 2.0
    weights, _, _ = e_step(q, cfg.epsilon, DualVariables(1, cfg).temperature)
    target = (weights.unsqueeze(-1) * actions).sum(0)
    mean = torch.zeros(1, 1, requires_grad=True)
    opt = torch.optim.Adam([mean], lr=0.05)
    for _ in range(300):
        opt.zero_grad()
        duals = DualVariables(1, cfg)
        mpo_policy_loss(mean, t_std, t_mean, t_std, actions, q, duals, cfg).loss.backward()
        opt.step()
    assert mean.item() == pytest.approx(target.item(), abs=1e-2)
    assert mean.item() > 0.1  # Moved towards higher Q.


def test_gaussian_kl_matches_torch_and_monte_carlo() -> None:
    torch.manual_seed(5)
    mp, sp = torch.randn(4, 3), torch.rand(4, 3) + 0.2
    mq, sq = torch.randn(4, 3), torch.rand(4, 3) + 0.2
    ref = torch.distributions.kl_divergence(
        torch.distributions.Normal(mp, sp), torch.distributions.Normal(mq, sq)
    )
    torch.testing.assert_close(gaussian_kl(mp, sp, mq, sq, per_dim=True), ref)
    torch.testing.assert_close(gaussian_kl(mp, sp, mq, sq), ref.sum(-1))
    x = mp + sp * torch.randn(200_000, 4, 3)
    mc = (gaussian_log_prob(x, mp, sp) - gaussian_log_prob(x, mq, sq)).mean(0)
    torch.testing.assert_close(mc, ref.sum(-1), atol=0.05, rtol=0.02)
    assert torch.all(gaussian_kl(mp, sp, mp, sp) < 1e-6)


def test_mixture_kl_upper_bound_holds() -> None:
    """Appendix: KL(p || sum_i beta_i q_i) <= min_i KL(p || q_i) - log beta_i."""
    torch.manual_seed(6)
    k, batch, a_dim = 4, 64, 3
    mean, std = torch.randn(batch, a_dim), torch.rand(batch, a_dim) + 0.3
    pm, ps = torch.randn(k, batch, a_dim) * 2, torch.rand(k, batch, a_dim) + 0.3
    beta = torch.softmax(torch.randn(k), 0)
    x = mean + std * torch.randn(20_000, batch, a_dim)
    log_ratio = gaussian_log_prob(x, mean, std) - mixture_log_prob(
        x, pm.unsqueeze(1), ps.unsqueeze(1), beta)
    estimate, stderr = log_ratio.mean(0), log_ratio.std(0) / math.sqrt(x.shape[0])
    bound = mixture_kl_upper_bound(mean, std, pm, ps, beta)
    assert torch.all(estimate <= bound + 4 * stderr)
    assert torch.all(estimate >= -4 * stderr)  # KL is non-negative.
    # The library estimator agrees with this direct one.
    lib = mixture_kl_estimate(mean, std, pm, ps, beta, num_samples=20_000)
    assert torch.all((lib - estimate).abs() <= 8 * stderr)
    # Single component: the estimator recovers the analytic KL (bound is then tight).
    one = mixture_kl_estimate(mean, std, pm[:1], ps[:1], torch.ones(1), num_samples=20_000)
    torch.testing.assert_close(one, gaussian_kl(mean, std, pm[0], ps[0]), atol=0.1, rtol=0.03)


def _mean_after_mpo_steps(config: MPOConfig, iterations: int = 600) -> float:
    """Mean of a policy improved by ``iterations`` MPO steps on a bandit whose critic, like the
    one of a bounded Box, sees ``clip(a, -1, 1)``: Q rises up to the bound, then is flat."""
    torch.manual_seed(0)
    duals = DualVariables(1, config)
    mean, std = torch.zeros(16, 1, requires_grad=True), torch.full((16, 1), 0.3)
    opt = torch.optim.Adam([mean], lr=3e-2)
    dual_opt = torch.optim.Adam(duals.parameters(), lr=1e-2)
    for _ in range(iterations):
        t_mean = mean.detach().clone()
        actions = t_mean + std * torch.randn(10, 16, 1)
        q = actions.clamp(-1.0, 1.0)[..., 0]
        loss = mpo_policy_loss(mean, std, t_mean, std, actions, q, duals, config).loss
        opt.zero_grad()
        dual_opt.zero_grad()
        loss.backward()
        opt.step()
        dual_opt.step()
        duals.clamp_()
    return mean.mean().item()


def test_out_of_bounds_penalty_keeps_the_mean_near_the_box() -> None:
    """Where the critic is flat beyond the bound, an unpenalised mean drifts outside the box
    (where the env's clip makes every sample the same action); the MO-MPO penalty holds it at
    an equilibrium that a larger bound ``epsilon_penalty`` moves closer to the box (the
    BoxHead preset's 0.02; docs/league.md, "their means saturate")."""
    common = dict(epsilon_mean=5e-2, epsilon_stddev=1e-4, init_temperature=1.0)
    free = _mean_after_mpo_steps(MPOConfig(action_penalization=False, **common))
    weak = _mean_after_mpo_steps(MPOConfig(epsilon_penalty=1e-3, **common))
    firm = _mean_after_mpo_steps(MPOConfig(epsilon_penalty=0.02, **common))
    assert firm < weak < free
    assert free > 1.8 and firm < 1.45
