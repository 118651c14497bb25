"""Population-based training, the outer loop of the paper's Algorithm 1 (Sec. 3.1).

Every agent ``w_j = (theta_j, theta^Q_j, theta^h_j)`` carries network parameters and the
hyper-parameters ``theta^h`` of its surrogate objective and learning process. The subroutines
of Algorithm 1 are small pure functions here:

* :func:`eligible`: enough environment steps since the last evolution event?
* :func:`select`: child = the agent of minimum fitness, parent uniform at random among the
  others;
* :func:`crossover`: uniform crossover of the child's and the parent's ``theta^h``;
* :func:`mutate`: multiplicative perturbations in each hyper-parameter's natural space,
  clipped to its bounds.

Inheriting network parameters (``(theta_j, theta^Q_j) <- (theta_l, theta^Q_l)``) is the
caller's business (``baselines.league.agent.Agent.inherit``): this module is NumPy only.
Initial distributions, bounds and mutation scales live in :class:`PBTConfig`.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

HyperParameters = dict[str, float]
"""``theta^h`` as a flat mapping: ``alpha/<channel>``, ``gamma/<channel>``, ``beta/<i>``,
``lambda``, ``policy_lr``, ``critic_lr`` (see :func:`football_hyper_specs`)."""

#: Spaces in which a hyper-parameter is sampled and perturbed.
SPACES = ("linear", "log", "log1m")


@dataclass(frozen=True)
class HyperSpec:
    """Initial distribution, bounds and mutation of one hyper-parameter.

    ``space`` is where sampling and mutation act: ``"log"`` for positive scales (learning
    rates, alpha, lambda, beta), ``"log1m"`` for discounts (``log(1 - gamma)``, so a perturbation
    changes the horizon ``1 / (1 - gamma)`` by a factor), ``"linear"`` otherwise. The initial
    value is uniform in that space on ``[init_low, init_high]``; a mutation multiplies the
    transformed distance by a factor uniform in ``[1 - scale, 1 + scale]`` (for ``"linear"``:
    adds ``scale * (high - low) * U(-1, 1)``), and the result is clipped to ``[low, high]``.
    """

    name: str
    init_low: float
    init_high: float
    low: float
    high: float
    space: str = "log"
    scale: float = 0.2

    def __post_init__(self) -> None:
        if self.space not in SPACES:
            raise ValueError(f"{self.name}: space must be one of {SPACES}, got {self.space!r}")
        if not self.low <= self.init_low <= self.init_high <= self.high:
            raise ValueError(f"{self.name}: need low <= init_low <= init_high <= high, got "
                             f"{self.low}, {self.init_low}, {self.init_high}, {self.high}")
        if self.space == "log" and self.low <= 0:
            raise ValueError(f"{self.name}: a log-space hyper-parameter needs low > 0")
        if self.space == "log1m" and self.high >= 1:
            raise ValueError(f"{self.name}: a discount (log1m space) needs high < 1")
        if not 0 <= self.scale < 1:
            raise ValueError(f"{self.name}: mutation scale must lie in [0, 1)")

    def _to(self, x: float) -> float:
        if self.space == "log":
            return math.log(x)
        if self.space == "log1m":
            return math.log1p(-x)
        return x

    def _from(self, y: float) -> float:
        if self.space == "log":
            return math.exp(y)
        if self.space == "log1m":
            return -math.expm1(y)
        return y

    def sample(self, rng: np.random.Generator) -> float:
        lo, hi = sorted((self._to(self.init_low), self._to(self.init_high)))
        return self.clip(self._from(float(rng.uniform(lo, hi))))

    def perturb(self, value: float, rng: np.random.Generator) -> float:
        u = float(rng.uniform(-1.0, 1.0))
        if self.space == "linear":
            return self.clip(value + self.scale * (self.high - self.low) * u)
        if self.space == "log":
            return self.clip(value * (1.0 + self.scale * u))
        return self.clip(1.0 - (1.0 - value) * (1.0 + self.scale * u))

    def clip(self, value: float) -> float:
        return float(min(max(value, self.low), self.high))


@dataclass(frozen=True)
class PBTConfig:
    """Everything the outer loop needs: hyper-parameter specs and evolution rates.

    ``eligible_steps``: environment steps (all agents together) between evolution events
    (*Eligible*). ``crossover_rate``: per hyper-parameter probability of taking the parent's
    value (*Crossover*). ``mutation_rate``: per hyper-parameter probability of a perturbation
    (*Mutate*).

    ``F_init`` of Algorithm 1 (the fitness of an agent before it has played, and of a child
    after *Select*) is no field here: it is 0.5 by construction. The football payoff table's
    beta prior ``B(1, 1)`` makes every unplayed pair 0.5, so a new or reset agent
    (``PayoffTable.reset_agent``) has Nash-averaging fitness 0.5 (``baselines.league.payoff``);
    a drill member is scored after its first round, before any selection.
    """

    specs: tuple[HyperSpec, ...] = ()
    eligible_steps: int = 1_000_000
    crossover_rate: float = 0.5
    mutation_rate: float = 0.5

    def __post_init__(self) -> None:
        names = [s.name for s in self.specs]
        if len(set(names)) != len(names):
            raise ValueError(f"hyper-parameter names must be unique, got {names}")
        for rate in (self.crossover_rate, self.mutation_rate):
            if not 0 <= rate <= 1:
                raise ValueError(f"rates must lie in [0, 1], got {rate}")
        if self.eligible_steps < 1:
            raise ValueError("eligible_steps must be >= 1")

    @property
    def spec(self) -> dict[str, HyperSpec]:
        return {s.name: s for s in self.specs}

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> PBTConfig:
        d = dict(d)
        d.pop("initial_fitness", None)  # written by older versions, never read (F_init above)
        d["specs"] = tuple(HyperSpec(**s) for s in d.get("specs", ()))
        return cls(**d)


def football_hyper_specs(channels: Sequence[Any], num_priors: int = 0,
                         mutation_scale: float = 0.2,
                         lr_range: tuple[float, float] = (1e-4, 1e-3),
                         lambda_range: tuple[float, float] = (1e-3, 1e-1)
                         ) -> tuple[HyperSpec, ...]:
    """``theta^h`` of Sec. 3.4: per-channel alpha and gamma, beta_1..k, lambda, learning rates.

    Channels are ``baselines.mpo.RewardChannel``; each alpha starts within a factor 2 of the
    channel's default and each gamma within a factor 2 of its horizon; both learning rates
    start log-uniform in ``lr_range``, the prior-KL weight lambda in ``lambda_range``. The
    paper tunes these by PBT without publishing the distributions; the ranges here are this
    project's choice.
    """
    lr_low, lr_high = lr_range
    specs: list[HyperSpec] = []
    for ch in channels:
        a = float(ch.alpha)
        specs.append(HyperSpec(f"alpha/{ch.name}", a / 2, a * 2, a / 100, a * 100,
                               "log", mutation_scale))
        g = float(ch.gamma)
        horizon = 1.0 - g
        specs.append(HyperSpec(f"gamma/{ch.name}", max(0.0, 1 - 2 * horizon), 1 - horizon / 2,
                               0.5, 0.9999, "log1m", mutation_scale))
    for i in range(num_priors):
        specs.append(HyperSpec(f"beta/{i}", 0.5, 2.0, 1e-3, 1e3, "log", mutation_scale))
    if num_priors:
        specs.append(HyperSpec("lambda", *lambda_range, 1e-5, 10.0, "log", mutation_scale))
    for name in ("policy_lr", "critic_lr"):
        specs.append(HyperSpec(name, lr_low, lr_high, 1e-5, 1e-2, "log", mutation_scale))
    return tuple(specs)


def sample_hyperparameters(config: PBTConfig, rng: np.random.Generator) -> HyperParameters:
    """Draws ``theta^h`` from the initial distribution (Algorithm 1, line 5)."""
    return {s.name: s.sample(rng) for s in config.specs}


def eligible(steps_since_evolution: int, config: PBTConfig) -> bool:
    """*Eligible*: at least ``eligible_steps`` environment steps since the last evolution."""
    return steps_since_evolution >= config.eligible_steps


#: Fitness values closer than this are equal (Nash fitness comes from a solver's tolerance).
_FITNESS_TIE = 1e-6


def select(fitness: Sequence[float], rng: np.random.Generator) -> tuple[int, int] | None:
    """*Select*: ``(child, parent)``; child = minimum fitness (ties broken uniformly at
    random), parent uniform at random among the other agents. None when every agent is
    equally fit (e.g. a population that only drew): no agent is better to inherit from, and
    a fixed tie-break would overwrite the same agent at every event."""
    f = np.asarray(fitness, float)
    if f.ndim != 1 or len(f) < 2:
        raise ValueError(f"selection needs a population of at least 2, got fitness {f}")
    if not np.all(np.isfinite(f)):
        raise ValueError(f"fitness must be finite, got {f}")
    if np.ptp(f) <= _FITNESS_TIE:
        return None
    lowest = np.flatnonzero(f <= f.min() + _FITNESS_TIE)
    child = int(lowest[rng.integers(len(lowest))])
    others = [i for i in range(len(f)) if i != child]
    return child, int(others[rng.integers(len(others))])


def crossover(child: Mapping[str, float], parent: Mapping[str, float], config: PBTConfig,
              rng: np.random.Generator) -> HyperParameters:
    """*Crossover*: each hyper-parameter from the parent with probability ``crossover_rate``,
    else the child's own value."""
    if set(child) != set(parent):
        raise ValueError(f"child and parent hyper-parameters differ: {sorted(child)} vs "
                         f"{sorted(parent)}")
    return {k: float(parent[k] if rng.random() < config.crossover_rate else child[k])
            for k in child}


def mutate(theta: Mapping[str, float], config: PBTConfig,
           rng: np.random.Generator) -> HyperParameters:
    """*Mutate*: each hyper-parameter perturbed with probability ``mutation_rate``
    (:meth:`HyperSpec.perturb`); every value ends within its spec's bounds."""
    specs = config.spec
    missing = set(theta) - set(specs)
    if missing:
        raise KeyError(f"no HyperSpec for {sorted(missing)}")
    out = {}
    for k, v in theta.items():
        v = specs[k].perturb(v, rng) if rng.random() < config.mutation_rate else v
        out[k] = specs[k].clip(v)
    return out


@dataclass
class EvolutionEvent:
    """What one evolution step did (logged to ``evolution.csv``)."""

    env_steps: int
    child: int
    parent: int
    theta: HyperParameters = field(default_factory=dict)


def evolve(fitness: Sequence[float], thetas: Sequence[Mapping[str, float]], config: PBTConfig,
           rng: np.random.Generator) -> tuple[int, int, HyperParameters] | None:
    """Select, then ``Mutate(Crossover(theta_child, theta_parent))``; returns
    ``(child, parent, new child theta)``, or None when :func:`select` finds no fitter agent.
    The caller copies the parent's networks."""
    pair = select(fitness, rng)
    if pair is None:
        return None
    child, parent = pair
    theta = mutate(crossover(thetas[child], thetas[parent], config, rng), config, rng)
    return child, parent, theta
