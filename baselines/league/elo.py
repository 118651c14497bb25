"""Elo ratings (Elo 1978) of population agents against a held-out evaluator pool.

Paper Sec. 4.2: every agent plays matches against the evaluation agents at regular
intervals (64 matches of 90 s), Elo scores are computed from the results, and the top 3
agents by Elo are reported. Here ratings are updated online, match by match, with the usual
logistic expectation ``E_a = 1 / (1 + 10 ** ((R_b - R_a) / 400))`` and
``R_a += K (S_a - E_a)`` (``S`` = 1 win, 0.5 draw, 0 loss). Anchored players (by default the
``random`` evaluator, the paper's weakest) keep their rating, which fixes the scale's origin.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import Any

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
