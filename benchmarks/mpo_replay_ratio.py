"""Learning per unit of compute at several replay ratios: which ratio learns most per minute.

Each run (env, replay ratio, seed, loop) trains MPO for a fixed ``--budget`` of seconds on its
``--clock`` and is evaluated (deterministic policy, the trainer's evaluation seeds) every
``--eval-seconds``; evaluation time is not counted. ``--clock cpu`` counts the training
process's CPU seconds: with one torch thread that is the wall time the run would take on a
core of its own, so runs may share a busy machine (``--jobs``) and still be compared;
``--clock wall`` counts wall seconds (use it for ``--loop parallel``, whose learner runs in
another process, on a machine with free cores). Prints return, env steps and updates at every
evaluation, per ratio mean [min, max] over the seeds.

    python benchmarks/mpo_replay_ratio.py --env boxhead-follow --replay-ratios 160 32 8 \\
        --seeds 0 1 --budget 240 --jobs 6
    python benchmarks/mpo_replay_ratio.py --env Pendulum-v1 --budget 240
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import os
import time
from typing import Any

import numpy as np
from mpo_parallel_equivalence import make_trainer

from baselines.common.files import write_json


class _BudgetSpent(Exception):
    """Raised by the training callback once the run's budget is used."""


def run(env: str, ratio: float, seed: int, loop: str, budget: float, clock: str,
        eval_seconds: float, episodes: int) -> dict[str, Any]:
    """One run; ``curve``: (clock seconds, env steps, updates, return) at every evaluation."""
    import torch

    torch.set_num_threads(1)
    now = time.process_time if clock == "cpu" else time.perf_counter
    trainer = make_trainer(env, seed=seed, replay_ratio=ratio, eval_every=0,
                           checkpoint_every=0, parallel=loop == "parallel", learner_threads=1)
    curve: list[tuple[float, int, int, float]] = []
    start, wall, paused = now(), time.perf_counter(), 0.0

    def evaluate(t: Any, spent: float) -> None:
        nonlocal paused
        mark = now()
        curve.append((round(spent, 1), t.counters.env_steps, t.counters.learner_steps,
                      t.evaluate(episodes)))
        paused += now() - mark

    def callback(t: Any) -> None:
        spent = now() - start - paused
        if spent >= budget:
            evaluate(t, spent)
            raise _BudgetSpent
        if spent >= eval_seconds * (len(curve) + 1):
            evaluate(t, spent)

    try:
        trainer.train(10**9, progress=False, callback=callback)
    except _BudgetSpent:
        pass
    trainer.close()
    return {"env": env, "replay_ratio": ratio, "seed": seed, "loop": loop, "clock": clock,
            "curve": curve, "wall_s": round(time.perf_counter() - wall, 1),
            "load": round(os.getloadavg()[0], 2)}


def _run(job: tuple[Any, ...]) -> dict[str, Any]:
    return run(*job)


def summary(results: list[dict[str, Any]]) -> list[str]:
    """Per env and ratio: at each evaluation mean [min, max] return over seeds, mean steps."""
    lines = []
    for key in sorted({(r["env"], r["loop"], r["replay_ratio"]) for r in results},
                      key=lambda k: (k[0], k[1], -k[2])):
        runs = [r for r in results if (r["env"], r["loop"], r["replay_ratio"]) == key]
        n = min(len(r["curve"]) for r in runs)
        lines.append(f"{key[0]} {key[1]} replay ratio {key[2]:g}, seeds "
                     f"{[r['seed'] for r in runs]}:")
        for i in range(n):
            rows = np.array([r["curve"][i] for r in runs])
            lines.append(f"  {rows[:, 0].mean():6.0f} s  steps {rows[:, 1].mean():8.0f}  "
                         f"updates {rows[:, 2].mean():7.0f}  return {rows[:, 3].mean():8.1f} "
                         f"[{rows[:, 3].min():.1f}, {rows[:, 3].max():.1f}]")
    return lines


def main(argv: list[str] | None = None) -> dict[str, Any]:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--env", default="boxhead-follow",
                   help="a Gymnasium id (control_config) or boxhead-follow (Stage 2 preset)")
    p.add_argument("--replay-ratios", type=float, nargs="+", default=[160.0, 32.0, 8.0])
    p.add_argument("--seeds", type=int, nargs="+", default=[0])
    p.add_argument("--loop", choices=("sync", "parallel"), default="sync")
    p.add_argument("--budget", type=float, default=240.0, help="seconds of --clock per run")
    p.add_argument("--clock", choices=("cpu", "wall"), default="cpu",
                   help="cpu: the training process's CPU seconds; wall: wall seconds")
    p.add_argument("--eval-seconds", type=float, default=30.0,
                   help="--clock seconds between evaluations")
    p.add_argument("--eval-episodes", type=int, default=5)
    p.add_argument("--jobs", type=int, default=1, help="runs at once (processes)")
    p.add_argument("--json", default=None, help="write the curves here")
    args = p.parse_args(argv)
    if args.loop == "parallel" and args.clock == "cpu":
        p.error("--loop parallel needs --clock wall (its learner's CPU is another process's)")
    jobs = [(args.env, ratio, seed, args.loop, args.budget, args.clock, args.eval_seconds,
             args.eval_episodes) for seed in args.seeds for ratio in args.replay_ratios]
    results = []
    with mp.get_context("spawn").Pool(args.jobs) as pool:
        for r in pool.imap_unordered(_run, jobs):  # Printed as each run ends.
            results.append(r)
            last = r["curve"][-1]
            print(f"{r['env']} ratio {r['replay_ratio']:g} seed {r['seed']} {r['loop']}: "
                  f"return {last[3]:.1f} after {last[0]:.0f} {r['clock']} s, {last[1]} steps, "
                  f"{last[2]} updates ({r['wall_s']:.0f} s wall, load {r['load']}); curve "
                  f"{json.dumps(r['curve'])}", flush=True)
        pool.close()
        pool.join()
    lines = summary(results)
    print("\n".join(lines))
    out = {"args": vars(args), "results": results}
    if args.json:
        write_json(args.json, out)
    return out


if __name__ == "__main__":
    main()
