"""How fast the league's payoff table forgets: the simulation behind ``PAIR_DECAY`` (issue 31).

The paper decays "the counts of pairwise win/loss results" exponentially (appendix
"Multi-Agent Population Fitness Measure") without a rate. Until this change every count
decayed by 0.99 at every match anywhere in the population (``scope="global"`` here); now a
pair's counts decay by ``decay`` when that pair plays (``scope="pair"``,
``baselines.league.payoff.PayoffTable``). Matchmaking is the league's: pairs uniform with
replacement (``baselines.league.match.sample_pair``).

For each population size, scope and rate it reports, after ``--matches`` matches:

* ``winner_payoff``: mean payoff ``M[0, j]`` of an agent that beats everyone (the others
  draw among themselves), and ``nash_gap``: its Nash-averaging fitness minus the others'
  mean (the PBT selection signal);
* ``evidence``: the mean decayed count behind an entry of the winner's row (matches per
  pair, for decisive results);
* ``tracking``: after an agent that lost every match turns into one that wins every match,
  the number of league matches until its mean payoff against the others passes 0.5
  (``tracking_pair``: the same in matches of one of its pairs).

    python benchmarks/payoff_decay.py                  # populations 4 and 16, the table
    python benchmarks/payoff_decay.py --sizes 4 --decays 0.9 0.95 0.98
"""

from __future__ import annotations

import argparse
import json
from typing import Any

import numpy as np

from baselines.league.match import sample_pair
from baselines.league.payoff import PayoffTable

#: The decay the league used before, applied to every count at every match.
GLOBAL_DECAY = 0.99


def _record(table: PayoffTable, scope: str, i: int, j: int, result: int, decay: float) -> None:
    if scope == "global":  # the old rule: everything forgets at every match
        table.wins *= decay
        table.losses *= decay
    table.record(i, j, result)


def _table(size: int, scope: str, decay: float) -> PayoffTable:
    if scope not in ("pair", "global"):
        raise ValueError(f"scope must be 'pair' or 'global', got {scope!r}")
    return PayoffTable(size, decay=decay if scope == "pair" else 1.0)


def _winner_result(i: int, j: int, winner: int) -> int:
    if i == j or winner not in (i, j):
        return 0
    return 1 if i == winner else -1


def _mean_vs_others(table: PayoffTable, agent: int) -> float:
    others = [k for k in range(table.size) if k != agent]
    return float(np.mean(table.payoff()[agent, others]))


def always_winner(size: int, scope: str, decay: float, matches: int,
                  seed: int = 0) -> dict[str, float]:
    """Agent 0 beats everyone, the others draw: its mean payoff, Nash gap and evidence."""
    rng = np.random.default_rng(seed)
    table = _table(size, scope, decay)
    for _ in range(matches):
        i, j = sample_pair(size, rng)
        _record(table, scope, i, j, _winner_result(i, j, 0), decay)
    _, fitness = table.fitness()
    return {"winner_payoff": _mean_vs_others(table, 0),
            "nash_gap": float(fitness[0] - np.mean(fitness[1:])),
            "evidence": float(np.mean(table.evidence()[0, 1:]))}


def tracking(size: int, scope: str, decay: float, warmup: int, seed: int = 0,
             limit: int = 200_000) -> dict[str, float]:
    """Agent 0 loses every match for ``warmup`` matches, then wins every one: league matches
    (and matches of its pair with agent 1) until its mean payoff against the others passes
    0.5; ``inf`` beyond ``limit``."""
    rng = np.random.default_rng(seed)
    table = _table(size, scope, decay)
    for _ in range(warmup):
        i, j = sample_pair(size, rng)
        _record(table, scope, i, j, -_winner_result(i, j, 0), decay)
    pair_matches = 0
    for n in range(1, limit + 1):
        i, j = sample_pair(size, rng)
        pair_matches += {i, j} == {0, 1}
        _record(table, scope, i, j, _winner_result(i, j, 0), decay)
        if _mean_vs_others(table, 0) > 0.5:
            return {"tracking": float(n), "tracking_pair": float(pair_matches)}
    return {"tracking": float("inf"), "tracking_pair": float("inf")}


def simulate(size: int, scope: str, decay: float, matches: int, seeds: int = 5
             ) -> dict[str, Any]:
    """The figures of the module docs, averaged over ``seeds`` matchmaking seeds."""
    rows = [{**always_winner(size, scope, decay, matches, seed),
             **tracking(size, scope, decay, matches, seed)} for seed in range(seeds)]
    out: dict[str, Any] = {"size": size, "scope": scope, "decay": decay, "matches": matches}
    out.update({k: float(np.mean([r[k] for r in rows])) for k in rows[0]})
    return out


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--sizes", type=int, nargs="+", default=[4, 16])
    p.add_argument("--decays", type=float, nargs="+", default=[0.9, 0.95, 0.98, 0.99])
    p.add_argument("--matches", type=int, nargs="+", default=None,
                   help="matches per population size (default 500 for 4, 4000 for 16: "
                        "about one 90-minute BoxHead run, and a larger league)")
    p.add_argument("--seeds", type=int, default=5)
    p.add_argument("--json", action="store_true", help="print JSON rows")
    args = p.parse_args()
    matches = args.matches or [500 if n <= 4 else 4000 for n in args.sizes]
    print("| population | matches | scope | decay | winner payoff | Nash gap | evidence "
          "| tracking (matches) | tracking (pair matches) |")
    print("| ---: | ---: | --- | ---: | ---: | ---: | ---: | ---: | ---: |")
    for size, n in zip(args.sizes, matches, strict=True):
        settings = [("global", GLOBAL_DECAY)] + [("pair", d) for d in args.decays]
        for scope, decay in settings:
            row = simulate(size, scope, decay, n, args.seeds)
            if args.json:
                print(json.dumps(row))
            print(f"| {size} | {n} | {scope} | {decay:g} | {row['winner_payoff']:.3f} | "
                  f"{row['nash_gap']:.3f} | {row['evidence']:.1f} | {row['tracking']:.0f} | "
                  f"{row['tracking_pair']:.0f} |", flush=True)


if __name__ == "__main__":
    main()
