"""Elo ratings (Elo 1978) of population agents against a held-out evaluator pool.

Paper Sec. 4.2: every agent plays matches against the evaluation agents at regular
intervals (64 matches of 90 s), Elo scores are computed from the results, and the top 3
agents by Elo are reported. Here ratings are updated online, match by match, with the usual
logistic expectation ``E_a = 1 / (1 + 10 ** ((R_b - R_a) / 400))`` and
``R_a += K (S_a - E_a)`` (``S`` = 1 win, 0.5 draw, 0 loss). Anchored players (by default the
``random`` evaluator, the paper's weakest) keep their rating, which fixes the scale's origin.

``fit_elo`` is the batch form for frozen players (snapshots of one run scored after
training, ``benchmarks/league_curve.py``): the maximum-likelihood ratings of the same
logistic model given every series' wins, draws and losses at once, so the order of the
matches does not matter and ratings do not lag behind the results.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np

#: Rating of a newcomer and of the anchor.
INITIAL_RATING = 1000.0
#: Update step.
DEFAULT_K = 16.0


def expected_score(rating_a: float, rating_b: float) -> float:
    """Expected score of ``a`` against ``b`` (probability of a win, draws counting half)."""
    return 1.0 / (1.0 + 10.0 ** ((rating_b - rating_a) / 400.0))


def score_of(result: int) -> float:
    """Match result +1 / 0 / -1 (a's side) -> Elo score 1 / 0.5 / 0."""
    if result not in (-1, 0, 1):
        raise ValueError(f"match result must be +1, 0 or -1, got {result!r}")
    return (result + 1) / 2.0


def elo_update(rating_a: float, rating_b: float, result: int,
               k: float = DEFAULT_K) -> tuple[float, float]:
    """New ``(R_a, R_b)`` after one match; the update is zero-sum."""
    delta = k * (score_of(result) - expected_score(rating_a, rating_b))
    return rating_a + delta, rating_b - delta


class EloTable:
    """Online Elo over named players; players in ``anchors`` are never updated."""

    def __init__(self, k: float = DEFAULT_K, anchors: Iterable[str] = ("random",),
                 ratings: Mapping[str, float] | None = None) -> None:
        self.k = float(k)
        self.anchors = set(anchors)
        self.ratings: dict[str, float] = dict(ratings or {})

    def rating(self, name: str) -> float:
        return self.ratings.setdefault(name, INITIAL_RATING)

    def record(self, a: str, b: str, result: int) -> None:
        """One match of ``a`` against ``b`` with ``result`` from ``a``'s side."""
        ra, rb = elo_update(self.rating(a), self.rating(b), result, self.k)
        if a not in self.anchors:
            self.ratings[a] = ra
        if b not in self.anchors:
            self.ratings[b] = rb

    def set(self, name: str, rating: float) -> None:
        self.ratings[name] = float(rating)

    def state_dict(self) -> dict[str, Any]:
        return {"k": self.k, "anchors": sorted(self.anchors), "ratings": dict(self.ratings)}

    @classmethod
    def from_state_dict(cls, state: Mapping[str, Any]) -> EloTable:
        return cls(state["k"], state["anchors"], state["ratings"])


def top_k(ratings: Mapping[str, float], names: Iterable[str],
          k: int = 3) -> list[tuple[str, float]]:
    """The ``k`` best of ``names`` by rating (the paper reports the top 3 agents' Elo)."""
    return sorted(((n, ratings[n]) for n in names), key=lambda x: -x[1])[:k]


#: One series of matches: ``(a, b, wins, draws, losses)``, counted from ``a``'s side.
Series = tuple[str, str, int, int, int]


def fit_elo(series: Iterable[Series], anchors: Mapping[str, float] | None = None,
            prior_sd: float | None = 400.0) -> dict[str, float]:
    """Maximum-likelihood Elo ratings of every player in ``series``.

    The log-likelihood of each match's score ``S`` (1 win, 0.5 draw, 0 loss) is
    ``S log E + (1 - S) log(1 - E)`` with ``E = expected_score``; ``anchors`` (default
    ``random`` at 1000) are held fixed. ``prior_sd`` adds a Gaussian prior of that many Elo
    points around ``INITIAL_RATING`` to the free players (a player that wins every match
    would otherwise rate infinitely high); ``None`` gives the pure maximum-likelihood fit.
    """
    from scipy.optimize import minimize

    anchors = {"random": INITIAL_RATING} if anchors is None else dict(anchors)
    rows = [(a, b, int(w), int(d), int(lo)) for a, b, w, d, lo in series]
    if not rows:
        raise ValueError("fit_elo needs at least one series of matches")
    if any(min(w, d, lo) < 0 for *_, w, d, lo in rows):
        raise ValueError("wins, draws and losses must be non-negative counts")
    names = sorted({n for a, b, *_ in rows for n in (a, b)})
    free = [n for n in names if n not in anchors]
    index = {n: i for i, n in enumerate(free)}
    games = np.array([w + d + lo for *_, w, d, lo in rows], float)
    points = np.array([w + 0.5 * d for *_, w, d, _ in rows], float)
    fixed = np.array([[anchors.get(a, 0.0), anchors.get(b, 0.0)] for a, b, *_ in rows])
    ia = np.array([index.get(a, -1) for a, *_ in rows])
    ib = np.array([index.get(b, -1) for _, b, *_ in rows])
    scale = np.log(10.0) / 400.0

    def loss(x: np.ndarray) -> tuple[float, np.ndarray]:
        ra = np.where(ia >= 0, x[ia], fixed[:, 0])
        rb = np.where(ib >= 0, x[ib], fixed[:, 1])
        z = scale * (ra - rb)
        log_e, log_not_e = -np.logaddexp(0.0, -z), -np.logaddexp(0.0, z)
        nll = -np.sum(points * log_e + (games - points) * log_not_e)
        g_z = -(points - games / (1.0 + np.exp(-z))) * scale  # d nll / d ra
        grad = np.zeros_like(x)
        np.add.at(grad, ia[ia >= 0], g_z[ia >= 0])
        np.add.at(grad, ib[ib >= 0], -g_z[ib >= 0])
        if prior_sd is not None:
            nll += 0.5 * np.sum(((x - INITIAL_RATING) / prior_sd) ** 2)
            grad += (x - INITIAL_RATING) / prior_sd ** 2
        return float(nll), grad

    x0 = np.full(len(free), INITIAL_RATING)
    ratings = dict(anchors)
    if free:
        result = minimize(loss, x0, jac=True, method="L-BFGS-B")
        ratings.update({n: float(r) for n, r in zip(free, result.x)})
    return {n: ratings[n] for n in names}
