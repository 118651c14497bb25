"""Learning evidence for Stage 3 on BoxHead (issue 12): train a population, then measure.

1. Trains (or resumes) ``python -m baselines.stage3 --walker boxhead --population 4`` in
   ``--workdir`` for ``--minutes`` (skip with ``--no-train``); Elo vs the evaluator pool over
   training is in ``WORKDIR/elo.csv`` / ``elo.png``.
2. Plays the run's top agent (``best_agent.json``) and, as the baseline, the ``random``
   evaluator against each opponent (``random``, ``chaser``) for ``--matches`` matches of
   ``--seconds`` (the paper's 90 s; sides alternate), records every match
   (``baselines.analysis.RecordingWrapper``) and reports the mean goal difference with a
   95 % interval (Student t on the per-match differences) and the team's behaviour
   statistics from ``baselines.analysis`` (possession, ball-to-goal velocity, ball control,
   close to ball, speed; the paper's direction: trained agents hold the ball more and move it
   toward the goal faster than random).
3. Reports where the top agent's means lie (share outside the action box and their spread
   over states, per dimension; ``baselines.policy.diagnostics``).

    python benchmarks/league_boxhead.py --workdir runs/league_boxhead --minutes 90 \
        [--train-seconds 45 --past-opponents 0.5]
    python benchmarks/league_boxhead.py --workdir runs/league_boxhead --no-train --matches 64

Writes ``WORKDIR/benchmark.json``; ``--jobs 2`` plays the four series in two processes.
``--ship`` copies the measured top agent into the package as ``football_env/data/
league_boxhead.json|safetensors`` (the ``league_boxhead`` policy and evaluator) with its
provenance (command, run summary, code version, these measurements).
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import tempfile
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

#: Behaviour statistics reported per series (``baselines.analysis.registry`` keys).
STATISTICS = ("possession", "ball_to_goal_velocity", "ball_control", "close_to_ball", "speed")


def measure(spec: str, opponent: str, matches: int, seconds: float, seed: int = 0
            ) -> dict[str, Any]:
    """``spec`` against ``opponent`` over ``matches`` 1v1 BoxHead matches of ``seconds``."""
    from scipy import stats as scipy_stats

    import football_env
    from baselines.analysis.recorder import RecordingWrapper
    from baselines.analysis.recording import load_recording
    from baselines.analysis.registry import by_key
    from baselines.league.evaluators import evaluator_team
    from baselines.league.match import play_match

    diffs: list[int] = []
    goals: list[tuple[int, int]] = []  # (for, against) per match
    values: dict[str, list[float]] = {k: [] for k in STATISTICS}
    with tempfile.TemporaryDirectory() as tmp:
        env = RecordingWrapper(football_env.parallel_env(team_size=1, walker="boxhead",
                                                         time_limit=seconds), tmp,
                               record_qpos=False)
        for m in range(matches):
            home = m % 2 == 0
            ours = evaluator_team(spec, env, seed + m)
            theirs = evaluator_team(opponent, env, seed + 10_000 + m)
            out = play_match(env, *((ours, theirs) if home else (theirs, ours)), seed=seed + m)
            side = 0 if home else 1
            goals.append((out.score[side], out.score[1 - side]))
            diffs.append(goals[-1][0] - goals[-1][1])
            rec = load_recording(env.paths[-1])
            for key in STATISTICS:
                values[key].append(float(by_key(key).fn(rec)[side]))
        env.close()
    d = np.asarray(diffs, float)
    scored, conceded = (int(x) for x in np.sum(goals, axis=0))
    half = (float(scipy_stats.t.ppf(0.975, len(d) - 1) * d.std(ddof=1) / np.sqrt(len(d)))
            if len(d) > 1 else float("nan"))
    return {"goal_diff": float(d.mean()), "ci95_low": float(d.mean() - half),
            "ci95_high": float(d.mean() + half), "wins": int(np.sum(d > 0)),
            "draws": int(np.sum(d == 0)), "losses": int(np.sum(d < 0)),
            "goals_for": scored, "goals_against": conceded,
            **{k: float(np.nanmean(v)) for k, v in values.items()}, "matches": matches,
            "seconds": seconds}


def policy_means(spec: str) -> dict[str, list[float]]:
    """Where the policy's means lie over 4 matches of 300 steps against random actions
    (share outside the action box, spread over states: ``baselines.policy.diagnostics``)."""
    import football_env
    from baselines.policy import load_policy
    from baselines.policy.diagnostics import mean_statistics

    env = football_env.parallel_env(team_size=1, walker="boxhead")
    try:
        return mean_statistics(load_policy(spec), env)
    finally:
        env.close()


def training_flags(train_seconds: float | None, past_opponents: float | None,
                   bot_opponents: float | None = None,
                   training_bots: list[str] | None = None) -> list[str]:
    """The stage3 flags of the run's settings beyond the preset's."""
    flags = []
    if train_seconds is not None:
        flags += ["--train-seconds", f"{train_seconds:g}"]
    if past_opponents is not None:
        flags += ["--past-opponents", f"{past_opponents:g}"]
    if bot_opponents is not None:
        flags += ["--bot-opponents", f"{bot_opponents:g}", "--training-bots",
                  *(training_bots or ())]
    return flags


def ship(workdir: Path, report: dict[str, Any], command: str) -> Path:
    """Copies ``workdir``'s best agent into ``football_env/data`` with its provenance."""
    import football_env
    from baselines.common.files import write_json
    from baselines.common.provenance import code_version

    out = Path(football_env.__file__).parent / "data" / "league_boxhead"
    out.parent.mkdir(exist_ok=True)
    meta = json.loads((workdir / "best_agent.json").read_text())
    meta["provenance"] = {"command": command, "env_steps": meta.get("env_steps"),
                          "elo": meta.get("elo"), "code_version": code_version(),
                          "run": report["summary"],
                          "benchmark": {k: v for k, v in report.items() if k != "summary"}}
    shutil.copyfile(workdir / "best_agent.safetensors", out.with_suffix(".safetensors"))
    write_json(out.with_suffix(".json"), meta)
    for suffix in (".json", ".safetensors"):
        out.with_suffix(suffix).chmod(0o644)  # package data: readable by everyone
    return out.with_suffix(".json")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--workdir", type=Path, default=Path("runs/league_boxhead"))
    p.add_argument("--minutes", type=float, default=90.0)
    p.add_argument("--no-train", action="store_true")
    p.add_argument("--matches", type=int, default=64)
    p.add_argument("--seconds", type=float, default=90.0, help="match length (paper: 90 s)")
    p.add_argument("--jobs", type=int, default=1, help="processes playing the series")
    p.add_argument("--train-seconds", type=float, default=None,
                   help="training match length (stage3 --train-seconds; default the preset's)")
    p.add_argument("--past-opponents", type=float, default=None,
                   help="stage3 --past-opponents (share of matches against frozen past agents)")
    p.add_argument("--bot-opponents", type=float, default=None,
                   help="stage3 --bot-opponents (share of matches against --training-bots)")
    p.add_argument("--training-bots", nargs="*", default=None,
                   help="stage3 --training-bots (e.g. chaser_shooter defender)")
    p.add_argument("--ship", action="store_true",
                   help="copy the top agent into football_env/data (league_boxhead)")
    args = p.parse_args()
    if not args.no_train:
        cmd = [sys.executable, "-m", "baselines.stage3", "--walker", "boxhead",
               "--population", "4", "--minutes", str(args.minutes), "--workdir",
               str(args.workdir), "--no-progress",
               *training_flags(args.train_seconds, args.past_opponents, args.bot_opponents,
                               args.training_bots)]
        if (args.workdir / "league.json").exists():
            cmd.append("--resume")
        subprocess.run(cmd, check=True)
    best = str(args.workdir / "best_agent.json")
    report: dict[str, Any] = {"summary": json.loads((args.workdir / "summary.json").read_text())}
    series = [(f"{who}_vs_{opponent}", spec, opponent)
              for who, spec in (("best_agent", best), ("random", "random"))
              for opponent in ("random", "chaser")]
    with ProcessPoolExecutor(max_workers=args.jobs) as pool:
        futures = [pool.submit(measure, spec, opponent, args.matches, args.seconds)
                   for _, spec, opponent in series]
        for (key, _, _), future in zip(series, futures):
            report[key] = future.result()
            print(key, json.dumps(report[key]), flush=True)
    report["best_agent_means"] = policy_means(best)
    print("best_agent_means", json.dumps(report["best_agent_means"]), flush=True)
    (args.workdir / "benchmark.json").write_text(json.dumps(report, indent=1))
    if args.ship:
        saved = json.loads((args.workdir / "config.json").read_text())
        command = " ".join(["python -m baselines.stage3 --walker boxhead --population 4 "
                            f"--minutes {report['summary']['elapsed_s'] / 60:.0f} "
                            f"--workdir {args.workdir}",
                            *training_flags(saved["train_time_limit"],
                                            saved.get("past_opponents") or None,
                                            saved.get("bot_opponents") or None,
                                            saved.get("training_bots"))])
        print("shipped", ship(args.workdir, report, command))


if __name__ == "__main__":
    main()
