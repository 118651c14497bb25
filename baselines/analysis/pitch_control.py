"""Potential pitch control field (PPCF; Spearman 2018) with the paper's simplified motion model.

Appendix "Off-Ball Scoring Opportunity": at the moment of a pass the ball travels to a target
``r`` at a constant reference speed ``v_b``; each player keeps moving in a straight line at
their current velocity during the reaction time ``t_r``, then runs straight to ``r`` at the
reference speed ``v_p``. Player ``j``'s expected intercept time is therefore

    tau_j(r) = t_r + |r - (x_j + v_j t_r)| / v_p.

Following Spearman, the probability that ``j`` can reach ``r`` by time ``T`` is the logistic
``f_j(T) = 1 / (1 + exp(-pi / (sqrt(3) sigma) (T - tau_j)))`` and control accrues once the ball
has arrived (``T >= |r - x_ball| / v_b``) at rate

    dPPCF_j/dT = (1 - sum_k PPCF_k) f_j(T) lambda_j.

The ODE is integrated with an exponential (exact for piecewise-constant rates) midpoint
scheme, so the per-point sum over all players is ``1 - exp(-integral of all rates)`` and never
exceeds 1; integration stops when the uncontrolled remainder is below ``tolerance``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

DEFAULT_PLAYER_SPEED = 2.0  # m/s, used only if no speeds are recorded
DEFAULT_BALL_SPEED = 6.0  # m/s, used only if a team made no passes


@dataclass(frozen=True)
class MotionParams:
    """Per-team motion model. ``player_speed`` (v_p) and ``ball_speed`` (v_b) are fitted from
    recordings (:func:`baselines.analysis.obso.fit_team_model`); the rest are Spearman's."""

    player_speed: float = DEFAULT_PLAYER_SPEED
    ball_speed: float = DEFAULT_BALL_SPEED
    reaction_time: float = 0.5  # t_r, the paper's value
    tti_sigma: float = 0.45  # s, spread of the intercept-time logistic (Spearman)
    control_rate: float = 4.3  # lambda, 1/s (Spearman)


def intercept_times(pos: np.ndarray, vel: np.ndarray, targets: np.ndarray,
                    speed: np.ndarray, reaction_time: float | np.ndarray) -> np.ndarray:
    """(n, G) expected time for each player to reach each target under the simple model."""
    reaction_time = np.broadcast_to(np.asarray(reaction_time, float), (len(pos),))
    start = pos + vel * reaction_time[:, None]
    dist = np.linalg.norm(targets[None] - start[:, None], axis=-1)
    return reaction_time[:, None] + dist / np.asarray(speed, float)[:, None]


def reach_probability(t: np.ndarray | float, tau: np.ndarray, sigma: np.ndarray | float
                      ) -> np.ndarray:
    """Spearman's probability that a player with expected intercept time ``tau`` is at the
    target by time ``t``."""
    z = -np.pi / np.sqrt(3.0) / np.asarray(sigma, float) * (t - tau)
    return 1.0 / (1.0 + np.exp(np.clip(z, -50.0, 50.0)))


def player_pitch_control(pos: np.ndarray, vel: np.ndarray, ball_pos: np.ndarray,
                         targets: np.ndarray, params: list[MotionParams], ball_speed: float,
                         dt: float = 0.04, horizon: float | None = None,
                         tolerance: float = 1e-3) -> np.ndarray:
    """(n, G) probability that each player controls a ball passed to each target.

    ``pos``/``vel`` are (n, 2) horizontal states, ``params[j]`` is player ``j``'s motion model
    and ``ball_speed`` the passing team's v_b. Columns sum to at most 1 (to 1 - ``tolerance``
    once converged within ``horizon`` seconds after the ball's arrival; by default long enough
    for the fastest player to reach every target plus 10 s).
    """
    pos, vel, targets = (np.asarray(a, np.float64) for a in (pos, vel, targets))
    speeds = np.array([p.player_speed for p in params])
    reaction = np.array([p.reaction_time for p in params])
    sigma = np.array([p.tti_sigma for p in params])[:, None]
    rate = np.array([p.control_rate for p in params])[:, None]
    tau = intercept_times(pos, vel, targets, speeds, reaction)
    arrival = np.linalg.norm(targets - np.asarray(ball_pos, float)[:2], axis=-1) / ball_speed
    if horizon is None:
        horizon = float(np.max(np.clip(tau.min(0) - arrival, 0.0, None))) + 10.0
    control = np.zeros_like(tau)
    remaining = np.ones(len(targets))
    for k in range(int(np.ceil(horizon / dt))):
        t = arrival + (k + 0.5) * dt
        rates = rate * reach_probability(t, tau, sigma)
        total = rates.sum(0)
        gained = remaining * -np.expm1(-total * dt)
        control += gained * np.divide(rates, total, out=np.zeros_like(rates), where=total > 0)
        remaining -= gained
        if remaining.max() < tolerance:
            break
    return control
