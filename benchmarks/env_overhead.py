"""Where one env step's time goes outside the physics, measured inside the stepping loop.

    python benchmarks/env_overhead.py [--steps 1500] [--walker-version 2019]

Steps a 2v2 ``parallel_env`` on random actions (a reset every 300 steps) with a timer
around MuJoCo's physics calls and around each part of ``FootballParallelEnv.step``
(action checks, contact bookkeeping, rewards, observations, the PettingZoo dicts), and
prints microseconds per step for each. Measured in the loop, not on a warm repeated
call: right after ~2 ms of physics the Python and NumPy code runs with cold caches and
costs more than a microbenchmark of it says. The timers add about 1 us per call (the
physics timer 12 per step), so the shares are a little pessimistic; ``env_speed.py``
gives the untimed share of the physics limit.
"""

from __future__ import annotations

import argparse
import os
import time
from collections import defaultdict
from collections.abc import Callable

import mujoco
import numpy as np

import football_env

#: (label, owner attribute path, method) of the timed parts, outermost first.
PARTS = (
    ("action checks", "", "_joint_action"),
    ("simulate (physics and contacts)", "game", "simulate"),
    ("  contact bookkeeping: begin", "game.contacts", "begin_step"),
    ("  contact bookkeeping: end (falls)", "game.contacts", "end_step"),
    ("rewards", "game.rewards", "compute"),
    ("observations", "game", "observe"),
    ("observations + per-agent dicts", "", "_observations"),
)


def _owner(env, path: str):
    obj = env
    for name in filter(None, path.split(".")):
        obj = getattr(obj, name)
    return obj


def _timed(fn: Callable, totals: dict, key: str) -> Callable:
    def wrapper(*args, **kwargs):
        start = time.perf_counter()
        try:
            return fn(*args, **kwargs)
        finally:
            totals[key] += time.perf_counter() - start
    return wrapper


def measure(steps: int, walker_version: str) -> dict[str, float]:
    """Microseconds per step of the whole step, the physics calls and each of ``PARTS``."""
    env = football_env.parallel_env(walker_version=walker_version, time_limit=1e6)
    env.reset(seed=0)
    totals: dict[str, float] = defaultdict(float)
    for label, path, name in PARTS:
        owner = _owner(env, path)
        setattr(owner, name, _timed(getattr(owner, name), totals, label))
    physics = (mujoco.mj_step1, mujoco.mj_step2)
    mujoco.mj_step1, mujoco.mj_step2 = (_timed(f, totals, "physics (mj_step1 + mj_step2)")
                                        for f in physics)
    try:
        actions = np.random.default_rng(1).uniform(-1, 1, (steps, len(env.agents), 56))
        for i in range(steps):
            if i % 300 == 0:
                env.reset(seed=i)
            start = time.perf_counter()
            env.step(dict(zip(env.agents, actions[i])))
            totals["step"] += time.perf_counter() - start
    finally:
        mujoco.mj_step1, mujoco.mj_step2 = physics
    return {k: 1e6 * v / steps for k, v in totals.items()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=1500)
    parser.add_argument("--walker-version", default="2019", choices=["2019", "2020"])
    args = parser.parse_args()
    us = measure(args.steps, args.walker_version)
    physics = us["physics (mj_step1 + mj_step2)"]
    print(f"2v2 humanoids, walker {args.walker_version}, {args.steps} steps; load "
          + " ".join(f"{x:.1f}" for x in os.getloadavg()))
    print(f"{'step':40s} {us['step']:8.0f} us")
    print(f"{'physics (mj_step1 + mj_step2)':40s} {physics:8.0f} us")
    print(f"{'outside the physics':40s} {us['step'] - physics:8.0f} us "
          f"({physics / us['step']:.1%} of the step is physics)")
    for label, _, _ in PARTS:
        print(f"  {label:38s} {us[label]:8.0f} us")


if __name__ == "__main__":
    main()
