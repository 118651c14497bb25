"""Learning evidence for Stage 3 on BoxHead (issue 12): train a population, then measure.

1. Builds a teacher prior (``python -m baselines.stage3.teacher``: the ``--teacher`` bot,
   default ``chaser_shooter``, distilled with one DAgger round into ``WORKDIR_teacher``;
   ``--teacher none`` skips it) and trains (or resumes) ``python -m baselines.stage3 --walker
   boxhead --population 4`` in ``--workdir`` for ``--minutes`` regularised toward it with the
   thirteenth run's settings (``RECIPE``; flags after ``--`` go to stage3 last and override
   them; skip training with ``--no-train``). Elo vs the evaluator pool over training is in
   ``WORKDIR/elo.csv`` / ``elo.png``; ``benchmarks/league_curve.py`` rates the frozen top
   agents afterwards with paper-length matches.
2. Plays the run's top agent (``best_agent.json``, or a frozen agent named by ``--agent``)
   and, as the baseline, the ``random`` evaluator against each opponent (``random``,
   ``chaser``) for ``--matches`` matches of ``--seconds`` (the paper's 90 s; sides
   alternate; seeds ``--first-seed`` and up, 10 000 by default: away from training's),
   records every match (``baselines.analysis.RecordingWrapper``) and reports the series as
   ``benchmarks/evaluate.py`` does (``baselines.league.evaluation``: mean goal difference
   with a 95 % interval, W / D / L, stall share) and the team's behaviour statistics from
   ``baselines.analysis`` (possession, ball-to-goal velocity, ball control, close to ball,
   speed; the paper's direction: trained agents hold the ball more and move it toward the
   goal faster than random).
3. Reports where the top agent's means lie (share outside the action box and their spread
   over states, per dimension; ``baselines.policy.diagnostics``).

    python benchmarks/league_boxhead.py --workdir runs/league_boxhead --minutes 86
    python benchmarks/league_boxhead.py --workdir runs/lb_local --minutes 86 -- --backend local
    python benchmarks/league_boxhead.py --workdir runs/league_boxhead --no-train --matches 64

Writes ``WORKDIR/benchmark.json``; ``--jobs 2`` plays the four series in two processes.
``--ship`` copies the measured top agent into the package as ``football_env/data/
league_boxhead.json|safetensors`` (the ``league_boxhead`` policy and evaluator) with its
provenance (the commands that trained it, from ``WORKDIR/commands.txt`` and the teacher
prior's metadata; run summary, code version, these measurements).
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

from baselines.league.evaluation import EVALUATION_SEED

#: Behaviour statistics reported per series (``baselines.analysis.registry`` keys).
STATISTICS = ("possession", "ball_to_goal_velocity", "ball_control", "close_to_ball", "speed")

#: The teacher prior of the eleventh to thirteenth runs (docs/league.md, "Teacher priors").
TEACHER_FLAGS = ["--matches", "80", "--opponents", "random", "chaser_shooter", "defender",
                 "--distill-steps", "4000", "--seeds", "0", "1", "--dagger-rounds", "1"]
#: The thirteenth run's stage3 settings beyond the boxhead preset (docs/league.md).
RECIPE = ["--prior-lambda", "0.2", "0.5", "--past-opponents", "0.5", "--eval-seconds", "90",
          "--eval-matches", "8", "--eval-every", "120000", "--backend", "ray", "--workers", "2"]


def measure(spec: str, opponent: str, matches: int, seconds: float, seed: int = 0
            ) -> dict[str, Any]:
    """``spec`` against ``opponent`` over ``matches`` 1v1 BoxHead matches of ``seconds`` on
    seeds ``seed``, ``seed + 1``, ... (``baselines.league.evaluation``: sides alternate; goal
    difference with its 95 % interval, W / D / L, stall share), with the behaviour
    statistics of each match's recording."""
    from baselines.analysis.recorder import RecordingWrapper
    from baselines.analysis.recording import load_recording
    from baselines.analysis.registry import by_key
    from baselines.league.evaluation import make_env, play_series, summarise

    def behaviour(env: Any, side: int) -> dict[str, float]:
        rec = load_recording(env.paths[-1])
        return {key: float(by_key(key).fn(rec)[side]) for key in STATISTICS}

    with tempfile.TemporaryDirectory() as tmp:
        env = RecordingWrapper(make_env(1, "boxhead", seconds), tmp, record_qpos=False)
        try:
            records = play_series(spec, opponent, range(seed, seed + matches), env, behaviour)
        finally:
            env.close()
    return summarise(records)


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


def ship(workdir: Path, report: dict[str, Any], agent: Path | None = None) -> Path:
    """Copies ``workdir``'s best agent (or the frozen ``agent`` file of the run) into
    ``football_env/data`` with its provenance."""
    import football_env
    from baselines.common.files import write_json
    from baselines.common.provenance import code_version
    from baselines.stage3.cli import recorded_commands

    out = Path(football_env.__file__).parent / "data" / "league_boxhead"
    out.parent.mkdir(exist_ok=True)
    agent = workdir / "best_agent.json" if agent is None else agent.with_suffix(".json")
    meta = json.loads(agent.read_text())
    commands = recorded_commands(workdir)
    prior = json.loads((workdir / "config.json").read_text()).get("regularise_to")
    if prior and Path(prior).with_suffix(".json").exists():
        teacher = json.loads(Path(prior).with_suffix(".json").read_text()).get("command")
        commands = [teacher, *commands] if teacher else commands
    meta["provenance"] = {"command": " && ".join(commands), "env_steps": meta.get("env_steps"),
                          "elo": meta.get("elo"), "code_version": code_version(),
                          "run": report["summary"],
                          "benchmark": {k: v for k, v in report.items() if k != "summary"}}
    shutil.copyfile(agent.with_suffix(".safetensors"), out.with_suffix(".safetensors"))
    write_json(out.with_suffix(".json"), meta)
    for suffix in (".json", ".safetensors"):
        out.with_suffix(suffix).chmod(0o644)  # package data: readable by everyone
    return out.with_suffix(".json")


def train(workdir: Path, minutes: float, teacher: str, extra: list[str]) -> None:
    """The teacher prior (unless ``teacher`` is ``none`` or its file exists), then stage3
    with ``RECIPE`` and ``extra`` (resumed when ``workdir`` holds a run)."""
    cmd = [sys.executable, "-m", "baselines.stage3", "--walker", "boxhead", "--population",
           "4", "--minutes", str(minutes), "--workdir", str(workdir), "--no-progress", *RECIPE]
    if teacher != "none":
        prior = workdir.with_name(workdir.name + "_teacher")
        if not prior.with_suffix(".safetensors").exists():
            subprocess.run([sys.executable, "-m", "baselines.stage3.teacher", "--teacher",
                            teacher, "--out", str(prior), *TEACHER_FLAGS], check=True)
        cmd += ["--regularise-to", str(prior.with_suffix(".safetensors"))]
    if (workdir / "league.json").exists():
        cmd.append("--resume")
    subprocess.run([*cmd, *extra], check=True)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--workdir", type=Path, default=Path("runs/league_boxhead"))
    p.add_argument("--minutes", type=float, default=86.0,
                   help="training budget; the final Elo round follows (86: ~89 min in all)")
    p.add_argument("--no-train", action="store_true")
    p.add_argument("--matches", type=int, default=64)
    p.add_argument("--seconds", type=float, default=90.0, help="match length (paper: 90 s)")
    p.add_argument("--first-seed", type=int, default=EVALUATION_SEED,
                   help="seed of the first match (far from the training seeds)")
    p.add_argument("--jobs", type=int, default=1, help="processes playing the series")
    p.add_argument("--teacher", default="chaser_shooter",
                   help="registered policy distilled into the teacher prior ('none': no prior)")
    p.add_argument("--agent", type=Path, default=None,
                   help="measure (and ship) this frozen agent of the run, e.g. "
                        "WORKDIR/past/past_6.json (default: WORKDIR/best_agent.json)")
    p.add_argument("--ship", action="store_true",
                   help="copy the top agent into football_env/data (league_boxhead)")
    p.add_argument("stage3_args", nargs=argparse.REMAINDER,
                   help="after --: more python -m baselines.stage3 flags (override RECIPE)")
    args = p.parse_args()
    if not args.no_train:
        extra = args.stage3_args
        train(args.workdir, args.minutes, args.teacher, extra[extra[:1] == ["--"]:])
    best = str(args.agent or args.workdir / "best_agent.json")
    report: dict[str, Any] = {"summary": json.loads((args.workdir / "summary.json").read_text())}
    series = [(f"{who}_vs_{opponent}", spec, opponent)
              for who, spec in (("best_agent", best), ("random", "random"))
              for opponent in ("random", "chaser")]
    with ProcessPoolExecutor(max_workers=args.jobs) as pool:
        futures = [pool.submit(measure, spec, opponent, args.matches, args.seconds,
                               args.first_seed) for _, spec, opponent in series]
        for (key, _, _), future in zip(series, futures):
            report[key] = future.result()
            print(key, json.dumps(report[key]), flush=True)
    report["best_agent_means"] = policy_means(best)
    print("best_agent_means", json.dumps(report["best_agent_means"]), flush=True)
    (args.workdir / "benchmark.json").write_text(json.dumps(report, indent=1))
    if args.ship:
        print("shipped", ship(args.workdir, report, args.agent))


if __name__ == "__main__":
    main()
