"""Environment speed: ours beside dm_control soccer and raw ``mj_step``, in one run.

    python benchmarks/env_speed.py [--steps 600] [--vector-steps 150] [--matches 1 2 4 8 16]

Measures, on uniformly random actions (2v2 humanoids, walker 2019 by default):
  * one env (PettingZoo ``parallel_env``): control steps/s with observations, rewards
    and events, and reset time; beside raw ``mujoco.mj_step`` on our compiled model
    along the same trajectory (the one-core physics limit: mj_step/s / substeps),
    alternated ``--repeats`` times, best of each;
  * dm_control's composer soccer with the same walkers (upright initializer);
  * the machine: ``football_env.vector`` with matches on every core (one thread per
    core) against the all-core physics limit (cores x one-core mj_step rate /
    substeps), raw ``mj_step`` in threads (does the GIL let the cores work?) and
    ``mujoco.rollout`` (open-loop, its own thread pool) as physics-only references,
    and a Gymnasium ``AsyncVectorEnv`` of single envs (one process per core);
  * scaling: 1, 2, 4, ... matches in one process: control steps/s of all matches
    together, and memory per match (resident, and allocated by MuJoCo).
The one-env share of the physics limit is also given in CPU time (``time.thread_time``
of both loops). Prints the load average (``os.getloadavg``) beside each section and the
cores the vector env kept busy (CPU time / wall time): other processes on the machine skew every
figure (with Linux's autogroup scheduling a loaded machine gives this session one fair
share however many threads or processes it runs), so compare figures of one run only.
"""

from __future__ import annotations

import argparse
import os
import time

import gymnasium as gym
import mujoco
import numpy as np

import football_env
from football_env.reference import dm_control_soccer
from football_env.vector import FootballSelfPlayVectorEnv, default_num_threads


def load() -> str:
    return "load " + " ".join(f"{x:.1f}" for x in os.getloadavg())


def rss_mb() -> float:
    """Resident memory of this process (MB)."""
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20


def allocated_mb(envs: FootballSelfPlayVectorEnv) -> float:
    """MuJoCo memory allocated per match (MB): its MjData (buffer and arena, mostly never
    touched, so beyond the resident figure) and its share of the per-thread models."""
    games = envs.batch.games
    models = {id(g.scene.model): g.scene.model.nbuffer for g in games}
    data = sum(g.scene.data.nbuffer + g.scene.data.narena for g in games)
    return (data + sum(models.values())) / len(games) / 2**20


def bench_ours(steps: int, resets: int, walker_version: str) -> dict[str, float]:
    env = football_env.parallel_env(walker_version=walker_version, time_limit=1e6)
    rng = np.random.default_rng(0)
    env.reset(seed=0)
    actions = rng.uniform(-1, 1, (steps, len(env.agents), 56))
    start, cpu = time.perf_counter(), time.thread_time()
    for i in range(steps):
        env.step(dict(zip(env.agents, actions[i])))
    step_rate = steps / (time.perf_counter() - start)
    cpu_rate = steps / (time.thread_time() - cpu)
    start = time.perf_counter()
    for seed in range(resets):
        env.reset(seed=seed)
    reset_ms = 1e3 * (time.perf_counter() - start) / resets
    return {"steps_per_s": step_rate, "cpu_steps_per_s": cpu_rate, "reset_ms": reset_ms}


def bench_physics(steps: int, walker_version: str) -> dict[str, float]:
    """Raw mj_step on our model under random actions (the same states as the env sees)."""
    env = football_env.parallel_env(walker_version=walker_version, time_limit=1e6)
    env.reset(seed=0)
    scene = env.game.scene
    m, d = scene.model, scene.data
    rng = np.random.default_rng(0)
    n = steps * scene.n_substeps
    controls = rng.uniform(-1, 1, (steps, scene.num_players, 56))
    start, cpu = time.perf_counter(), time.thread_time()
    for i in range(steps):
        d.ctrl[scene.actuator_ids] = controls[i]
        for _ in range(scene.n_substeps):
            mujoco.mj_step(m, d)
    rate = n / (time.perf_counter() - start)
    cpu_rate = n / (time.thread_time() - cpu)
    return {"mj_step_per_s": rate, "control_limit_per_s": rate / scene.n_substeps,
            "cpu_control_limit_per_s": cpu_rate / scene.n_substeps}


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


def bench_vector(envs: FootballSelfPlayVectorEnv, steps: int) -> tuple[float, float]:
    """Control steps per second of all matches together, and the cores this process kept
    busy meanwhile (CPU time / wall time)."""
    envs.reset(seed=0)
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (8, envs.num_envs, envs.num_agents, 56))
    start, cpu = time.perf_counter(), time.process_time()
    for i in range(steps):
        envs.step(actions[i % 8])
    wall = time.perf_counter() - start
    return envs.num_envs * steps / wall, (time.process_time() - cpu) / wall


def bench_threaded_physics(envs: FootballSelfPlayVectorEnv, steps: int) -> dict[str, float]:
    """Raw mj_step (no Python per substep) on the matches' own data, one thread per chunk,
    and ``mujoco.rollout`` of the same number of steps: physics-only references."""
    runner, scene = envs.batch.runner, envs.batch.games[0].scene
    n_sub = scene.n_substeps
    games = envs.batch.games

    def work(chunk):
        for _ in range(steps):
            for j in chunk:
                for _ in range(n_sub):
                    mujoco.mj_step(games[j].scene.model, games[j].scene.data)

    start = time.perf_counter()
    runner.run(work)
    threads = len(games) * steps / (time.perf_counter() - start)
    from mujoco import rollout

    m = scene.model
    size = mujoco.mj_stateSize(m, mujoco.mjtState.mjSTATE_FULLPHYSICS)
    state = np.empty((len(games), size))
    for j, g in enumerate(games):
        mujoco.mj_getState(g.scene.model, g.scene.data, state[j],
                           mujoco.mjtState.mjSTATE_FULLPHYSICS)
    control = np.zeros((len(games), steps * n_sub, m.nu))
    datas = [mujoco.MjData(m) for _ in range(runner.num_threads)]
    with rollout.Rollout(nthread=runner.num_threads) as pool:
        pool.rollout(m, datas, state, control)  # warm-up
        start = time.perf_counter()
        pool.rollout(m, datas, state, control)
        rolled = len(games) * steps / (time.perf_counter() - start)
    return {"threads": threads, "rollout": rolled}


def bench_async(steps: int, num_envs: int, walker_version: str) -> float:
    envs = gym.vector.AsyncVectorEnv(
        [lambda: gym.make("HumanoidFootball-v0", time_limit=1e6, walker_version=walker_version)
         for _ in range(num_envs)])
    envs.reset(seed=0)
    envs.action_space.seed(0)
    start = time.perf_counter()
    for _ in range(steps):
        envs.step(envs.action_space.sample())
    elapsed = time.perf_counter() - start
    envs.close()
    return num_envs * steps / elapsed


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=600)
    parser.add_argument("--resets", type=int, default=30)
    parser.add_argument("--vector-steps", type=int, default=150,
                        help="control steps per configuration of the multi-match figures")
    parser.add_argument("--matches", type=int, nargs="+", default=[1, 2, 4, 8, 16])
    parser.add_argument("--walker-version", default="2019", choices=["2020", "2019"])
    parser.add_argument("--repeats", type=int, default=3,
                        help="ours and raw mj_step alternate this often; the best of each counts")
    args = parser.parse_args(argv)
    cores = default_num_threads()
    v = args.walker_version
    print(f"humanoid 2v2, walker {v}, control 30 ms, physics 5 ms, random actions; "
          f"{cores} cores; {load()}")

    # Both follow the same trajectory (same seed and actions), so the comparison is fair.
    runs = [(bench_ours(args.steps, args.resets, v), bench_physics(args.steps, v))
            for _ in range(args.repeats)]
    ours = {"steps_per_s": max(r[0]["steps_per_s"] for r in runs),
            "cpu_steps_per_s": max(r[0]["cpu_steps_per_s"] for r in runs),
            "reset_ms": min(r[0]["reset_ms"] for r in runs)}
    cpu_limit = max(r[1]["cpu_control_limit_per_s"] for r in runs)
    physics = max((r[1] for r in runs), key=lambda p: p["mj_step_per_s"])
    peer = bench_dm_control(min(args.steps, 300), max(3, args.resets // 5), v)
    limit = physics["control_limit_per_s"]
    print(f"\none env ({args.steps} steps, best of {args.repeats}; {load()})")
    print(f"{'':34s}{'steps/s':>10s}{'reset ms':>10s}")
    print(f"{'humanoid-football':34s}{ours['steps_per_s']:10.0f}{ours['reset_ms']:10.2f}")
    print(f"{'dm_control soccer':34s}{peer['steps_per_s']:10.0f}{peer['reset_ms']:10.2f}")
    print(f"{'physics limit, one core (mj_step/6)':34s}{limit:10.0f}"
          f"      ({physics['mj_step_per_s']:.0f} mj_step/s)")
    print(f"ratio vs dm_control: {ours['steps_per_s'] / peer['steps_per_s']:.2f}x steps/s, "
          f"{peer['reset_ms'] / ours['reset_ms']:.0f}x faster reset; "
          f"share of the one-core physics limit: {ours['steps_per_s'] / limit:.0%} "
          f"(in CPU time, which other load skews less: {ours['cpu_steps_per_s'] / cpu_limit:.1%})")

    print(f"\nmatches in one process ({args.vector_steps} steps each, {cores} threads)")
    print(f"{'matches':>8s}{'steps/s':>10s}{'x one env':>10s}{'MB/match':>10s}"
          f"{'(alloc)':>9s}{'cores busy':>12s}   load")
    table = {}
    for n in args.matches:
        before = rss_mb()
        envs = FootballSelfPlayVectorEnv(n, walker_version=v, time_limit=1e6)
        envs.reset(seed=0)
        memory = (rss_mb() - before) / n
        rate, busy = bench_vector(envs, args.vector_steps)
        table[n] = (rate, envs)
        print(f"{n:8d}{rate:10.0f}{rate / ours['steps_per_s']:10.2f}{memory:10.0f}"
              f"{allocated_mb(envs):9.0f}{busy:12.2f}   {load()}")
        if n != max(args.matches):
            envs.close()
    best_n = max(args.matches)
    envs = table[best_n][1]
    refs = bench_threaded_physics(envs, max(20, args.vector_steps // 3))
    envs.close()
    best = max(rate for rate, _ in table.values())
    async_rate = bench_async(args.vector_steps, cores, v)
    ceiling = cores * limit
    print(f"\nthe machine ({cores} cores; {load()})")
    print(f"{'all-core physics limit (cores x one-core limit)':50s}{ceiling:8.0f} steps/s")
    print(f"{'football_env.vector, best of the table':50s}{best:8.0f}  "
          f"({best / ceiling:.0%} of the limit, {best / ours['steps_per_s']:.2f}x one env)")
    print(f"{f'raw mj_step in {cores} threads, {best_n} matches':50s}{refs['threads']:8.0f}  "
          f"({refs['threads'] / ceiling:.0%})")
    print(f"{f'mujoco.rollout, {best_n} matches, open loop':50s}{refs['rollout']:8.0f}  "
          f"({refs['rollout'] / ceiling:.0%})")
    print(f"{f'AsyncVectorEnv, {cores} processes':50s}{async_rate:8.0f}  "
          f"({async_rate / ours['steps_per_s']:.2f}x one env)")


if __name__ == "__main__":
    main()
