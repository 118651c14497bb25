"""Same learning per env step: seeded return curves of MPO's synchronous and parallel loops.

For each seed and loop (``MPOConfig.parallel`` False / True) one run of ``--steps`` env steps,
evaluated every ``--eval-every`` steps (deterministic policy, the trainer's evaluation seeds);
prints per loop and evaluation point the mean return and the seed range, and whether each
loop's mean lies inside the other's seed range at every point (the curves overlap within
their seed spread). Runs one after another in this process (a parallel run uses two cores).

    python benchmarks/mpo_parallel_equivalence.py                          # Pendulum, 3 seeds
    python benchmarks/mpo_parallel_equivalence.py --env boxhead-follow --steps 6000
"""

from __future__ import annotations

import argparse
import os
import time
from dataclasses import replace
from typing import Any

import numpy as np

from baselines.common.files import write_json


def make_trainer(env: str, **overrides: Any) -> Any:
    """A ``baselines.mpo.Trainer`` on ``env``: a Gymnasium id with ``control_config``, or
    ``boxhead-follow`` with the Stage 2 drill preset (``Stage2Config(walker="boxhead").mpo``);
    ``overrides`` replace config fields. Training and evaluation get separate env instances."""
    from baselines.mpo import Trainer
    from baselines.mpo.presets import control_config

    if env == "boxhead-follow":
        import drills  # noqa: F401  (registers the drill ids)
        from baselines.stage2.config import Stage2Config
        from baselines.stage2.run import make_drill_env

        s2 = Stage2Config(walker="boxhead")
        return Trainer(lambda: make_drill_env("follow", s2, None), replace(s2.mpo, **overrides),
                       eval_env_fn=lambda: make_drill_env("follow", s2, None))
    return Trainer(env, control_config(**overrides))


def run(env: str, parallel: bool, seed: int, steps: int, eval_every: int,
        episodes: int) -> dict[str, Any]:
    trainer = make_trainer(env, seed=seed, eval_every=eval_every, eval_episodes=episodes,
                           checkpoint_every=0, parallel=parallel)
    start = time.time()
    history = trainer.train(steps, progress=False)
    trainer.close()
    return {"parallel": parallel, "seed": seed, "curve": history.evals,
            "seconds": time.time() - start, "updates": trainer.counters.learner_steps}


def main(argv: list[str] | None = None) -> dict[str, Any]:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--env", default="Pendulum-v1",
                   help="a Gymnasium id (control_config) or boxhead-follow (Stage 2 preset)")
    p.add_argument("--steps", type=int, default=8_000, help="env steps per run")
    p.add_argument("--eval-every", type=int, default=2_000, help="env steps between evaluations")
    p.add_argument("--eval-episodes", type=int, default=3, help="episodes per evaluation")
    p.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2], help="seeds per loop")
    p.add_argument("--json", default=None, help="write the curves here")
    args = p.parse_args(argv)
    results = []
    for seed in args.seeds:
        for parallel in (False, True):
            r = run(args.env, parallel, seed, args.steps, args.eval_every, args.eval_episodes)
            results.append(r)
            print(f"seed {seed} {'parallel' if parallel else 'sync':8s} final "
                  f"{r['curve'][-1][1]:8.1f}  {r['seconds']:.0f} s  {r['updates']} updates  "
                  f"(load {os.getloadavg()[0]:.2f})", flush=True)
    curves = {mode: np.array([[v for _, v in r["curve"]] for r in results
                              if r["parallel"] == (mode == "parallel")])
              for mode in ("sync", "parallel")}
    points = [s for s, _ in results[0]["curve"]]
    print(f"\n{args.env}: return vs env steps, mean [min, max] over seeds {args.seeds}")
    for i, s in enumerate(points):
        print(f"{s:>8}  " + "  ".join(
            f"{mode} {c[:, i].mean():8.1f} [{c[:, i].min():8.1f}, {c[:, i].max():8.1f}]"
            for mode, c in curves.items()))
    sync, par = curves["sync"], curves["parallel"]
    overlap = bool(np.all((par.mean(0) >= sync.min(0)) & (par.mean(0) <= sync.max(0)))
                   and np.all((sync.mean(0) >= par.min(0)) & (sync.mean(0) <= par.max(0))))
    print(f"each loop's mean inside the other's seed range at every point: {overlap}")
    out = {"args": vars(args), "results": results, "overlap": overlap}
    if args.json:
        write_json(args.json, out)
    return out


if __name__ == "__main__":
    main()
