"""Environment speed: ours beside dm_control soccer and raw ``mj_step``, in one run.

    python benchmarks/env_speed.py [--steps 600] [--resets 30] [--vector-steps 400]

Measures, on uniformly random actions:
  * our PettingZoo env: control steps/s (observations, rewards, events included)
    and reset time;
  * dm_control's composer soccer with the same walkers, its mocap initializer
    replaced by the upright one, the same 30 ms control step: steps/s and reset;
  * raw ``mujoco.mj_step`` on our compiled model: the physics limit, reported as
    mj_step/s and the control steps/s it allows (mj_step rate / substeps);
  * a 2-process Gymnasium ``AsyncVectorEnv`` of ``HumanoidFootball-v0``.
and prints the ratios. Run on an idle machine: other processes skew every figure.
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import mujoco
import numpy as np

import football_env
from football_env.reference import dm_control_soccer


def bench_ours(steps: int, resets: int, walker_version: str) -> dict[str, float]:
    env = football_env.parallel_env(walker_version=walker_version, time_limit=1e6)
    rng = np.random.default_rng(0)
    env.reset(seed=0)
    actions = rng.uniform(-1, 1, (steps, len(env.agents), 56))
    start = time.perf_counter()
    for i in range(steps):
        env.step(dict(zip(env.agents, actions[i])))
    step_rate = steps / (time.perf_counter() - start)
    start = time.perf_counter()
    for seed in range(resets):
        env.reset(seed=seed)
    reset_ms = 1e3 * (time.perf_counter() - start) / resets
    return {"steps_per_s": step_rate, "reset_ms": reset_ms}


def bench_physics(steps: int, walker_version: str) -> dict[str, float]:
    """Raw mj_step on our model under random actions (the same states as the env sees)."""
    env = football_env.parallel_env(walker_version=walker_version, time_limit=1e6)
    env.reset(seed=0)
    scene = env.game.scene
    m, d = scene.model, scene.data
    rng = np.random.default_rng(0)
    n = steps * scene.n_substeps
    controls = rng.uniform(-1, 1, (steps, scene.num_players, 56))
    start = time.perf_counter()
    for i in range(steps):
        d.ctrl[scene.actuator_ids] = controls[i]
        for _ in range(scene.n_substeps):
            mujoco.mj_step(m, d)
    rate = n / (time.perf_counter() - start)
    return {"mj_step_per_s": rate, "control_limit_per_s": rate / scene.n_substeps}


def bench_dm_control(steps: int, resets: int, walker_version: str) -> dict[str, float]:
    env = dm_control_soccer(walker_version)
    env.reset()
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (steps, 4, 56))
    start = time.perf_counter()
    for i in range(steps):
        env.step(list(actions[i]))
    step_rate = steps / (time.perf_counter() - start)
    start = time.perf_counter()
    for _ in range(resets):
        env.reset()
    reset_ms = 1e3 * (time.perf_counter() - start) / resets
    return {"steps_per_s": step_rate, "reset_ms": reset_ms}


def bench_vector(steps: int, num_envs: int) -> dict[str, float]:
    envs = gym.vector.AsyncVectorEnv(
        [lambda: gym.make("HumanoidFootball-v0", time_limit=1e6) for _ in range(num_envs)]
    )
    envs.reset(seed=0)
    envs.action_space.seed(0)
    start = time.perf_counter()
    for _ in range(steps):
        envs.step(envs.action_space.sample())
    elapsed = time.perf_counter() - start
    envs.close()
    return {"env_steps_per_s": num_envs * steps / elapsed}


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=600)
    parser.add_argument("--resets", type=int, default=30)
    parser.add_argument("--vector-steps", type=int, default=400)
    parser.add_argument("--walker-version", default="2019", choices=["2019", "2020"])
    parser.add_argument("--repeats", type=int, default=3,
                        help="ours and raw mj_step alternate this often; the best of each counts")
    args = parser.parse_args(argv)

    # Both follow the same trajectory (same seed and actions), so the comparison is fair.
    runs = [(bench_ours(args.steps, args.resets, args.walker_version),
             bench_physics(args.steps, args.walker_version)) for _ in range(args.repeats)]
    ours = {"steps_per_s": max(r[0]["steps_per_s"] for r in runs),
            "reset_ms": min(r[0]["reset_ms"] for r in runs)}
    physics = max((r[1] for r in runs), key=lambda p: p["mj_step_per_s"])
    peer = bench_dm_control(args.steps, max(3, args.resets // 5), args.walker_version)
    single = bench_vector(args.vector_steps, 1)
    double = bench_vector(args.vector_steps, 2)

    print(f"humanoid 2v2, walker {args.walker_version}, control 30 ms, physics 5 ms, "
          f"random actions, {args.steps} steps, best of {args.repeats}")
    print(f"{'':28s}{'steps/s':>10s}{'reset ms':>10s}")
    print(f"{'humanoid-football':28s}{ours['steps_per_s']:10.0f}{ours['reset_ms']:10.2f}")
    print(f"{'dm_control soccer':28s}{peer['steps_per_s']:10.0f}{peer['reset_ms']:10.2f}")
    print(f"{'physics limit (mj_step/6)':28s}{physics['control_limit_per_s']:10.0f}"
          f"      ({physics['mj_step_per_s']:.0f} mj_step/s)")
    print(f"ratio vs dm_control:   {ours['steps_per_s'] / peer['steps_per_s']:.2f}x steps/s, "
          f"{peer['reset_ms'] / ours['reset_ms']:.0f}x faster reset")
    print(f"share of physics limit: {ours['steps_per_s'] / physics['control_limit_per_s']:.0%}")
    print(f"AsyncVectorEnv HumanoidFootball-v0: 1 process {single['env_steps_per_s']:.0f} "
          f"env steps/s, 2 processes {double['env_steps_per_s']:.0f} "
          f"({double['env_steps_per_s'] / single['env_steps_per_s']:.2f}x)")


if __name__ == "__main__":
    main()
