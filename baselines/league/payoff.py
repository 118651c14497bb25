"""Football fitness: the decayed empirical payoff matrix and Nash averaging.

Paper, appendix "Multi-Agent Population Fitness Measure": the ternary match outcome of
agents ``(i, j)`` is modelled as a beta distribution ``B(alpha, beta)`` whose ``alpha``
(``beta``) counts ``i``'s wins (losses) against ``j``; a draw counts towards both. "To account
for the continual learning of agents, we exponentially decay the counts of pairwise win/loss
results throughout training" (the paper gives no rate): here a pair's counts decay when that
pair plays, by ``decay`` per match of the pair, so every pair keeps about
``1 / (1 - decay)`` effective matches whatever the population size (``PAIR_DECAY`` = 0.95:
20; ``benchmarks/payoff_decay.py`` simulates the choice, docs/league.md "Payoff decay").
The payoff ``M[i, j]`` is the mean of that beta distribution (with a ``B(1, 1)`` prior, so
an unplayed pair is 0.5). The fitness is Nash averaging (Balduzzi et al. 2018,
"Re-evaluating evaluation"): ``f = M p`` with ``p`` the maximum-entropy Nash equilibrium of
the symmetric zero-sum meta-game, i.e. each agent's expected win rate against the Nash
mixture; agents in the Nash support have fitness 0.5.

Solving for ``p`` (:func:`max_entropy_nash`), all with SciPy:

1. The meta-game is ``A = (M - M^T) / 2`` (antisymmetric; equals ``M - 0.5`` when the counts
   are symmetric, as :class:`PayoffTable` keeps them). Its value ``v*`` (0 for antisymmetric
   ``A``) is one HiGHS linear program: ``max v  s.t.  A^T p >= v, sum p = 1, p >= 0``.
2. The Nash set is the polytope ``{p : A^T p >= v* - tol, sum p = 1, p >= 0}``. One LP per
   agent (``max p_i`` over the polytope) finds the largest possible support; the mean of those
   maximisers lies in the polytope's relative interior.
3. From there SLSQP maximises the (strictly concave) entropy over the polytope; the optimum is
   unique, so duplicated agents share their mass equally and leave everyone else's fitness
   unchanged (the invariance the paper cites).
"""

from __future__ import annotations

from typing import Any

import numpy as np

#: Decay of a pair's counts per match of that pair (``benchmarks/payoff_decay.py``).
PAIR_DECAY = 0.95
#: Tolerance on the equilibrium constraints ``A^T p >= v* - tol``.
NASH_TOLERANCE = 1e-7
#: Largest-possible Nash mass below which an agent is outside the support.
SUPPORT_THRESHOLD = 1e-6


def _check_square(m: np.ndarray, name: str) -> np.ndarray:
    m = np.asarray(m, float)
    if m.ndim != 2 or m.shape[0] != m.shape[1] or m.shape[0] == 0:
        raise ValueError(f"{name} must be a non-empty square matrix, got shape {m.shape}")
    if not np.all(np.isfinite(m)):
        raise ValueError(f"{name} must be finite")
    return m


def game_value(a: np.ndarray) -> tuple[float, np.ndarray]:
    """Value and one maximin strategy of the zero-sum game where the row player gets ``a``."""
    from scipy.optimize import linprog

    a = _check_square(a, "payoff")
    n = a.shape[0]
    c = np.zeros(n + 1)
    c[-1] = -1.0  # maximise v
    a_ub = np.hstack([-a.T, np.ones((n, 1))])  # v - (A^T p)_j <= 0
    a_eq = np.hstack([np.ones((1, n)), np.zeros((1, 1))])
    res = linprog(c, A_ub=a_ub, b_ub=np.zeros(n), A_eq=a_eq, b_eq=[1.0],
                  bounds=[(0, None)] * n + [(None, None)], method="highs")
    if not res.success:
        raise RuntimeError(f"HiGHS failed to solve the meta-game: {res.message}")
    return float(res.x[-1]), np.clip(res.x[:n], 0.0, None)


def max_entropy_nash(a: np.ndarray, tol: float = NASH_TOLERANCE) -> np.ndarray:
    """Maximum-entropy maximin strategy of the row player of zero-sum payoff ``a``
    (the Nash distribution of Nash averaging for antisymmetric ``a``); see the module docs."""
    from scipy.optimize import linprog, minimize

    a = _check_square(a, "payoff")
    n = a.shape[0]
    value, _ = game_value(a)
    # Nash polytope: -A^T p <= -(v* - tol), sum p = 1, p >= 0.
    a_ub, b_ub = -a.T, -(value - tol) * np.ones(n)
    a_eq, b_eq = np.ones((1, n)), [1.0]
    corners = []
    for i in range(n):
        c = np.zeros(n)
        c[i] = -1.0
        res = linprog(c, A_ub=a_ub, b_ub=b_ub, A_eq=a_eq, b_eq=b_eq, bounds=[(0, 1)] * n,
                      method="highs")
        if not res.success:
            raise RuntimeError(f"HiGHS failed on the Nash polytope: {res.message}")
        corners.append(np.clip(res.x, 0.0, None))
    start = np.mean(corners, axis=0)
    support = np.flatnonzero(start > SUPPORT_THRESHOLD)
    if len(support) <= 1:
        return _normalise(np.where(start > SUPPORT_THRESHOLD, start, 0.0))
    a_s = a[support]  # rows of the agents that can carry Nash mass

    def neg_entropy(q: np.ndarray) -> float:
        q = np.clip(q, 1e-300, None)
        return float(np.sum(q * np.log(q)))

    def grad(q: np.ndarray) -> np.ndarray:
        return np.log(np.clip(q, 1e-300, None)) + 1.0

    k = len(support)
    constraints = [
        {"type": "ineq", "fun": lambda q: a_s.T @ q - (value - tol), "jac": lambda q: a_s.T},
        {"type": "eq", "fun": lambda q: np.sum(q) - 1.0, "jac": lambda q: np.ones((1, k))},
    ]
    res = minimize(neg_entropy, start[support], jac=grad, bounds=[(0.0, 1.0)] * k,
                   constraints=constraints, method="SLSQP",
                   options={"ftol": 1e-12, "maxiter": 500})
    p = np.zeros(n)
    p[support] = res.x
    p = _normalise(p)
    # SLSQP may stop a hair outside the polytope; fall back to the interior start then.
    if not res.success or np.min(a.T @ p) < value - 10 * tol - 1e-6:
        return _normalise(np.where(start > SUPPORT_THRESHOLD, start, 0.0))
    return p


def _normalise(p: np.ndarray) -> np.ndarray:
    p = np.clip(np.asarray(p, float), 0.0, None)
    return p / p.sum()


def nash_averaging(m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(p, f)``: the max-entropy Nash ``p`` of the meta-game of win-rate matrix ``m`` and the
    fitness ``f = m p`` (expected win rate against the Nash mixture)."""
    m = _check_square(m, "payoff matrix")
    p = max_entropy_nash(0.5 * (m - m.T))
    return p, m @ p


class PayoffTable:
    """Decayed win / loss counts between population members, and the payoff they imply.

    ``record(i, j, result)`` adds one match with ``result`` +1 / 0 / -1 from ``i``'s side
    (``i == j`` is self-play); before counting, the counts of that pair (``[i, j]`` and
    ``[j, i]``) are multiplied by ``decay`` (exponential forgetting per match of the pair;
    other pairs keep theirs). Counts are kept symmetric (``wins[i, j] == losses[j, i]``), so
    ``payoff() + payoff().T == 1``.
    """

    def __init__(self, size: int, decay: float = PAIR_DECAY, prior: float = 1.0) -> None:
        if size < 1:
            raise ValueError("a payoff table needs at least one agent")
        if not 0 < decay <= 1:
            raise ValueError(f"decay must lie in (0, 1], got {decay}")
        if prior <= 0:
            raise ValueError("the beta prior count must be positive")
        self.decay, self.prior = float(decay), float(prior)
        self.wins = np.zeros((size, size))
        self.losses = np.zeros((size, size))
        self.matches = 0

    @property
    def size(self) -> int:
        return self.wins.shape[0]

    def record(self, i: int, j: int, result: int) -> None:
        if result not in (-1, 0, 1):
            raise ValueError(f"match result must be +1, 0 or -1, got {result!r}")
        if not (0 <= i < self.size and 0 <= j < self.size):
            raise ValueError(f"agents must lie in [0, {self.size}), got ({i}, {j})")
        for counts in (self.wins, self.losses):
            counts[i, j] *= self.decay
            if i != j:
                counts[j, i] *= self.decay
        pairs = [(i, j, result), (j, i, -result)] if i != j else [(i, i, result)]
        for a, b, r in pairs:
            if r >= 0:
                self.wins[a, b] += 1.0
            if r <= 0:
                self.losses[a, b] += 1.0
        if i == j and result != 0:  # self-play: one win and one loss of the same agent
            self.wins[i, i] += result < 0
            self.losses[i, i] += result > 0
        self.matches += 1

    def evidence(self) -> np.ndarray:
        """``wins + losses``: the decayed counts behind each entry beyond the prior (one per
        decisive match, two per draw)."""
        return self.wins + self.losses

    def payoff(self) -> np.ndarray:
        """``M[i, j]``: mean of ``B(prior + wins, prior + losses)``, i's win rate against j."""
        return (self.wins + self.prior) / (self.wins + self.losses + 2 * self.prior)

    def fitness(self) -> tuple[np.ndarray, np.ndarray]:
        """Nash averaging of :meth:`payoff`: ``(nash distribution, fitness)``."""
        return nash_averaging(self.payoff())

    def reset_agent(self, i: int) -> None:
        """Forgets agent ``i``'s results (after it inherited another agent's networks)."""
        for counts in (self.wins, self.losses):
            counts[i, :] = 0.0
            counts[:, i] = 0.0

    def state_dict(self) -> dict[str, Any]:
        return {"decay": self.decay, "prior": self.prior, "matches": self.matches,
                "wins": self.wins.tolist(), "losses": self.losses.tolist()}

    @classmethod
    def from_state_dict(cls, state: dict[str, Any]) -> PayoffTable:
        wins = np.asarray(state["wins"], float)
        table = cls(wins.shape[0], state["decay"], state["prior"])
        table.wins, table.losses = wins, np.asarray(state["losses"], float)
        table.matches = int(state["matches"])
        return table
