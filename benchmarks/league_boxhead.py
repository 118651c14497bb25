"""Learning evidence for Stage 3 on BoxHead (issue 12): train a population, then measure.

1. Trains (or resumes) ``python -m baselines.stage3 --walker boxhead --population 4`` in
   ``--workdir`` for ``--minutes`` (skip with ``--no-train``); Elo vs the evaluator pool over
   training is in ``WORKDIR/elo.csv`` / ``elo.png``.
2. Plays the run's top agent (``best_agent.json``) and, as the baseline, the ``random``
   evaluator against each opponent (``random``, ``chaser``) for ``--matches`` matches of
   ``--seconds`` (alternating sides) and reports the mean goal difference with a 95 %
   interval (normal approximation, 1.96 standard errors), the team's possession share
   and its mean ball-to-goal velocity (the paper's direction: trained agents hold the ball
   more and move it toward the goal faster than random).

    python benchmarks/league_boxhead.py --workdir runs/league_boxhead --minutes 90
    python benchmarks/league_boxhead.py --workdir runs/league_boxhead --no-train --matches 64

Writes ``WORKDIR/benchmark.json``.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np


def _team_of(possession: Any) -> int:
    """Possession info (``"home"``/``"away"``/None, or contract-1 ints) -> 0 / 1 / -1."""
    if isinstance(possession, str):
        return {"home": 0, "away": 1}.get(possession, -1)
    return -1 if possession is None else int(possession)


def measure(spec: str, opponent: str, matches: int, seconds: float, seed: int = 0
            ) -> dict[str, float]:
    import football_env
    from baselines.league.evaluators import evaluator_team
    from baselines.league.match import play_match
    from football_env.rewards import channel_key

    env = football_env.parallel_env(team_size=1, walker="boxhead", time_limit=seconds)
    diffs, possession, ball_to_goal = [], [], []
    vel_key = channel_key("velocity_ball_to_goal")
    for m in range(matches):
        home = m % 2 == 0
        ours, theirs = evaluator_team(spec, env, seed + m), evaluator_team(opponent, env,
                                                                            seed + 10_000 + m)
        our_team = 0 if home else 1
        agent = "home_0" if home else "away_0"
        held, vel, steps = 0, 0.0, 0

        def observe(obs, rewards, terms, truncs, infos, agent=agent, our_team=our_team):
            nonlocal held, vel, steps
            held += _team_of(infos[agent]["possession"]) == our_team
            vel += infos[agent][vel_key]
            steps += 1

        out = play_match(env, *((ours, theirs) if home else (theirs, ours)), seed=seed + m,
                         observers=[observe])
        diffs.append((out.score[0] - out.score[1]) * (1 if home else -1))
        possession.append(held / steps)
        ball_to_goal.append(vel / steps)
    d = np.asarray(diffs, float)
    half = 1.96 * d.std(ddof=1) / np.sqrt(len(d)) if len(d) > 1 else float("nan")
    return {"goal_diff": float(d.mean()), "ci95_low": float(d.mean() - half),
            "ci95_high": float(d.mean() + half), "possession": float(np.mean(possession)),
            "ball_to_goal_velocity": float(np.mean(ball_to_goal)), "matches": matches}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--workdir", type=Path, default=Path("runs/league_boxhead"))
    p.add_argument("--minutes", type=float, default=90.0)
    p.add_argument("--no-train", action="store_true")
    p.add_argument("--matches", type=int, default=64)
    p.add_argument("--seconds", type=float, default=15.0, help="match length (paper: 90)")
    args = p.parse_args()
    if not args.no_train:
        cmd = [sys.executable, "-m", "baselines.stage3", "--walker", "boxhead",
               "--population", "4", "--minutes", str(args.minutes), "--workdir",
               str(args.workdir), "--eval-every", "15000", "--eval-matches", "8"]
        if (args.workdir / "league.json").exists():
            cmd.append("--resume")
        subprocess.run(cmd, check=True)
    best = str(args.workdir / "best_agent.json")
    report: dict[str, Any] = {"summary": json.loads((args.workdir / "summary.json").read_text())}
    for who, spec in (("best_agent", best), ("random", "random")):
        for opponent in ("random", "chaser"):
            report[f"{who}_vs_{opponent}"] = measure(spec, opponent, args.matches, args.seconds)
            print(who, "vs", opponent, report[f"{who}_vs_{opponent}"], flush=True)
    (args.workdir / "benchmark.json").write_text(json.dumps(report, indent=1))


if __name__ == "__main__":
    main()
