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
    substeps), raw ``mj_step`` in threads and ``mujoco.rollout`` (its own thread
    pool) on the same open loop as physics-only references, and a Gymnasium
    ``AsyncVectorEnv`` of single envs (one process per core);
  * the same states: the vector env (and the one env) step by step against raw
    ``mj_step`` replaying each step's states and controls on the same threads
    (``bench_same_states``), the share of the physics limit least skewed by load,
    turbo clocks and the states' cost (falls, contacts);
  * scaling: 1, 2, 4, ... matches in one process: control steps/s of all matches
    together, and memory per match (resident, and allocated by MuJoCo); beside them the
    same matches split over one worker process per core (``num_processes``:
    ``football_env.processes``, no GIL shared between cores).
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
from typing import Any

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


#: The state raw mj_step replays: everything the dynamics read, warm-start included.
REPLAY_STATE = mujoco.mjtState.mjSTATE_FULLPHYSICS | mujoco.mjtState.mjSTATE_WARMSTART


def copy_to_scratch(games: list, scratch: list, actions: np.ndarray) -> None:
    """Each game's state and controls, with ``actions`` (games, players, 56) applied, into
    its scratch ``MjData``."""
    state = np.empty(mujoco.mj_stateSize(games[0].scene.model, REPLAY_STATE))
    for g, data, action in zip(games, scratch, actions):
        scene = g.scene
        mujoco.mj_getState(scene.model, scene.data, state, REPLAY_STATE)
        mujoco.mj_setState(scene.model, data, state, REPLAY_STATE)
        data.ctrl[:] = scene.data.ctrl
        data.ctrl[scene.actuator_ids] = action


def raw_substeps(games: list, scratch: list, indices) -> None:
    """One control step of raw mj_step on the scratch data of ``games[indices]``."""
    for j in indices:
        scene = games[j].scene
        scene.activate()
        for _ in range(scene.n_substeps):
            mujoco.mj_step(scene.model, scratch[j])


def bench_same_states(envs: Any, steps: int) -> dict[str, float]:
    """An env against raw ``mj_step`` on the very states it steps: before every step each
    match's state and controls are copied into a scratch ``MjData`` and simulated by raw
    mj_step (a vector env's: on its own threads, each match on its own pitch), then the
    env takes the step; the two alternate, so load and clock changes hit both alike.
    ``envs``: a ``FootballSelfPlayVectorEnv`` or a ``parallel_env``. Returns both rates and
    the env's share of the raw one (the physics limit on these states)."""
    vector = isinstance(envs, FootballSelfPlayVectorEnv)
    games = envs.batch.games if vector else [envs.game]
    scratch = [mujoco.MjData(g.scene.model) for g in games]
    shape = (len(games), envs.num_agents if vector else len(envs.agents), 56)
    rng = np.random.default_rng(1)
    raw_time = env_time = 0.0
    for _ in range(steps):
        actions = rng.uniform(-1, 1, shape)
        copy_to_scratch(games, scratch, actions)
        start = time.perf_counter()
        if vector:
            envs.batch.runner.run(lambda chunk: raw_substeps(games, scratch, chunk))
        else:
            raw_substeps(games, scratch, [0])
        raw_time += time.perf_counter() - start
        start = time.perf_counter()
        envs.step(actions if vector else dict(zip(envs.agents, actions[0])))
        env_time += time.perf_counter() - start
    n = len(games) * steps
    return {"env": n / env_time, "raw": n / raw_time, "share": raw_time / env_time}


def bench_rollout(envs: FootballSelfPlayVectorEnv, steps: int) -> dict[str, float]:
    """Open-loop physics from the matches' current states under random controls held for
    each control step: raw mj_step on the env's threads vs ``mujoco.rollout``."""
    from mujoco import rollout

    games, runner = envs.batch.games, envs.batch.runner
    scene = games[0].scene
    m, n_sub = scene.model, scene.n_substeps
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state = np.empty((len(games), mujoco.mj_stateSize(m, spec)))
    for j, g in enumerate(games):
        mujoco.mj_getState(g.scene.model, g.scene.data, state[j], spec)
    control = np.zeros((len(games), steps * n_sub, m.nu))
    held = np.random.default_rng(2).uniform(-1, 1, (len(games), steps, scene.actuator_ids.size))
    control[:, :, scene.actuator_ids.ravel()] = np.repeat(held, n_sub, axis=1)
    datas = [mujoco.MjData(m) for _ in games]

    def work(chunk):
        for j in chunk:
            mujoco.mj_setState(m, datas[j], state[j], spec)
            for t in range(steps * n_sub):
                datas[j].ctrl[:] = control[j, t]
                mujoco.mj_step(m, datas[j])

    start = time.perf_counter()
    runner.run(work)
    threads = len(games) * steps / (time.perf_counter() - start)
    with rollout.Rollout(nthread=runner.num_threads) as pool:
        pool.rollout(m, datas[:runner.num_threads], state, control)  # warm-up
        start = time.perf_counter()
        pool.rollout(m, datas[:runner.num_threads], state, control)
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
          f"{'(alloc)':>9s}{'cores busy':>12s}{f'{cores} processes':>13s}{'x one env':>10s}"
          "   load")
    table, processes = {}, {}
    for n in args.matches:
        before = rss_mb()
        envs = FootballSelfPlayVectorEnv(n, walker_version=v, time_limit=1e6)
        envs.reset(seed=0)
        memory = (rss_mb() - before) / n
        rate, busy = bench_vector(envs, args.vector_steps)
        table[n] = (rate, envs)
        if n >= cores > 1:
            forked = FootballSelfPlayVectorEnv(n, walker_version=v, time_limit=1e6,
                                               num_processes=cores)
            processes[n] = bench_vector(forked, args.vector_steps)[0]
            forked.close()
        spread = (f"{processes[n]:13.0f}{processes[n] / ours['steps_per_s']:10.2f}"
                  if n in processes else f"{'-':>13s}{'-':>10s}")
        print(f"{n:8d}{rate:10.0f}{rate / ours['steps_per_s']:10.2f}{memory:10.0f}"
              f"{allocated_mb(envs):9.0f}{busy:12.2f}{spread}   {load()}")
        if n != max(args.matches):
            envs.close()
    best_n = max(args.matches)
    envs = table[best_n][1]
    same = bench_same_states(envs, max(20, args.vector_steps // 3))
    refs = bench_rollout(envs, max(20, args.vector_steps // 3))
    envs.close()
    one = football_env.parallel_env(walker_version=v, time_limit=1e6)
    one.reset(seed=0)
    one_same = bench_same_states(one, max(60, args.vector_steps))
    best = max(rate for rate, _ in table.values())
    async_rate = bench_async(args.vector_steps, cores, v)
    ceiling = cores * limit
    print(f"\nthe machine ({cores} cores; {load()})")
    print(f"{'all-core physics limit (cores x one-core limit)':50s}{ceiling:8.0f} steps/s")
    print(f"{'football_env.vector, best of the table':50s}{best:8.0f}  "
          f"({best / ceiling:.0%} of the limit, {best / ours['steps_per_s']:.2f}x one env)")
    if processes:
        spread = max(processes.values())
        print(f"{f'football_env.vector, {cores} processes, best of the table':50s}"
              f"{spread:8.0f}  ({spread / ceiling:.0%} of the limit, "
              f"{spread / ours['steps_per_s']:.2f}x one env)")
    print(f"{f'raw mj_step in {cores} threads, {best_n} matches, open loop':50s}"
          f"{refs['threads']:8.0f}  ({refs['threads'] / ceiling:.0%})")
    print(f"{f'mujoco.rollout, {best_n} matches, the same open loop':50s}"
          f"{refs['rollout']:8.0f}  ({refs['rollout'] / ceiling:.0%})")
    print(f"\nthe same states, alternated step by step ({load()}):")
    print(f"{best_n} matches: football_env.vector {same['env']:.0f} steps/s, raw mj_step on "
          f"its states in its {cores} threads {same['raw']:.0f}: {same['share']:.1%}")
    print(f"one env (PettingZoo): {one_same['env']:.0f} steps/s, raw mj_step on its states "
          f"{one_same['raw']:.0f}: {one_same['share']:.1%}")
    print(f"{f'AsyncVectorEnv, {cores} processes':50s}{async_rate:8.0f}  "
          f"({async_rate / ours['steps_per_s']:.2f}x one env)")


if __name__ == "__main__":
    main()
