"""Evaluate a player against a pool: N matches per opponent, with intervals and stalls.

The player and the opponents are anything the evaluator pool plays
(``baselines.league.evaluators.evaluator_team``): ``random``, the scripted BoxHead bots
(``chaser``, ``chaser_shooter``, ``defender``), a shipped team (``league_boxhead``), an
exported policy file (``NAME.json`` + ``NAME.safetensors``: a run's ``best_agent.json``, a
frozen ``past/past_6.json``), or a comma-separated line-up for larger teams. Every match is
``--seconds`` long (the paper's 90 s), the player at home in even matches and away in odd
ones, match k on seed ``--first-seed + k`` (10 000 and up by default: far from the seeds
training uses). Protocol and metrics: ``baselines.league.evaluation``.

    python benchmarks/evaluate.py league_boxhead --opponents random chaser --matches 200
    python benchmarks/evaluate.py runs/lb/best_agent.json --opponents league_boxhead --jobs 2
    python benchmarks/evaluate.py chaser_shooter,defender --team-size 2 --opponents \\
        chaser_shooter,defender --matches 20 --seconds 45 --first-seed 0

Prints one table row per opponent (goal difference per match with its 95 % interval, W / D /
L, goals, stall share with its interval, mean longest stall, median time of the first goal)
and, with ``--out FILE.json``, writes the summaries and every match's record.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import Any

from baselines.common.files import write_json
from baselines.league.evaluation import (
    EVALUATION_SEED,
    evaluate,
    records_as_dicts,
    summarise,
)

HEADER = ("| vs | matches | goal difference per match [95 % CI] | W / D / L | goals "
          "| stall share [95 % CI] | longest stall (s) | first goal (median s) |")


def row(opponent: str, s: dict[str, Any]) -> str:
    first = "-" if s["first_goal_median_s"] is None else f"{s['first_goal_median_s']:.1f}"
    return (f"| {opponent} | {s['matches']} | {s['goal_diff']:+.2f} [{s['ci95_low']:+.2f}, "
            f"{s['ci95_high']:+.2f}] | {s['wins']} / {s['draws']} / {s['losses']} | "
            f"{s['goals_for']}-{s['goals_against']} | {s['stall_share']:.1%} "
            f"[{s['stall_ci95_low']:.1%}, {s['stall_ci95_high']:.1%}] | "
            f"{s['longest_stall_s']:.1f} | {first} |")


def main(argv: list[str] | None = None) -> dict[str, Any]:
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("player", help="registered policy, policy file or comma-separated line-up")
    p.add_argument("--opponents", nargs="+",
                   default=["random", "chaser", "chaser_shooter", "defender"],
                   help="the pool: one series against each")
    p.add_argument("--matches", type=int, default=200, help="matches per opponent")
    p.add_argument("--seconds", type=float, default=90.0, help="match length (paper: 90 s)")
    p.add_argument("--first-seed", type=int, default=EVALUATION_SEED,
                   help="seed of the first match (match k: first seed + k)")
    p.add_argument("--team-size", type=int, default=1, help="players per team")
    p.add_argument("--walker", default="boxhead", choices=["boxhead", "humanoid"])
    p.add_argument("--jobs", type=int, default=1, help="worker processes per series")
    p.add_argument("--out", type=Path, default=None, help="write summaries and records here")
    args = p.parse_args(argv)
    if args.matches < 1 or args.jobs < 1 or args.seconds <= 0:
        p.error("--matches and --jobs must be at least 1 and --seconds positive")
    report: dict[str, Any] = {"player": args.player, "protocol": {
        "seconds": args.seconds, "first_seed": args.first_seed, "team_size": args.team_size,
        "walker": args.walker, "sides": "alternating, the player at home in even matches"},
        "series": {}}
    print(f"{args.player}: {args.matches} matches of {args.seconds:g} s per opponent, "
          f"seeds {args.first_seed}-{args.first_seed + args.matches - 1}", flush=True)
    print(HEADER)
    print("| --- | ---: | --- | --- | --- | --- | ---: | ---: |", flush=True)
    for opponent in args.opponents:
        start = time.perf_counter()
        try:
            records = evaluate(args.player, opponent, args.matches, args.seconds,
                               args.first_seed, args.team_size, args.walker, args.jobs)
        except (ValueError, FileNotFoundError) as error:
            p.error(str(error))
        summary = summarise(records)
        summary["wall_s"] = time.perf_counter() - start
        report["series"][opponent] = {"summary": summary, "matches": records_as_dicts(records)}
        print(row(opponent, summary), flush=True)
        if args.out is not None:  # after every series, so a long run keeps what it has
            write_json(args.out, report)
    return report


if __name__ == "__main__":
    main()
