"""Trainer throughput before and after the threaded vector envs (issue 14), in one run.

Env steps per second of each trainer's whole loop (acting, replay, learning), with the
same settings in both columns; only how the envs are stepped differs:

* MPO (``baselines.mpo.Trainer``, ``control_config``) on ``--drill``: *before* = Gymnasium's
  ``SyncVectorEnv`` of single envs (one after another, as the trainer stepped its list of
  envs), *after* = the drill's threaded ``vector_entry_point``.
* SB3 PPO (``examples/train_drill_sb3.py``'s setting): *before* = ``DummyVecEnv``, also
  ``SubprocVecEnv`` (one process per env, SB3's way to use cores), *after* =
  ``wrappers.SB3VecEnv`` over the threaded vector env.
* Stage 3 league, BoxHead 1v1 boxhead preset: *before* = one training match per round,
  *after* = ``--matches-per-worker`` matches at once (``baselines.league.batch``).
* Stage 1 tracking (``--clips CLIPS.npz`` of ``python -m baselines.stage1 convert``): the
  ``recipe`` preset's PPO expert (4 envs, VecNormalize) on ``--snippet``: *before* =
  ``DummyVecEnv``, *after* = ``experts.training_env`` (threaded).

    python benchmarks/trainer_speed.py                       # all three, ~10 min on 2 cores
    python benchmarks/trainer_speed.py --only mpo --num-envs 2 4

Prints a table (and ``--json FILE``). Run it on a quiet machine: the threaded columns need
free cores; the load average is printed beside the figures.
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from typing import Any

import gymnasium as gym
import torch

import drills  # noqa: F401  (registers the drill ids)


def mpo_speed(drill: str, num_envs: int, steps: int, threaded: bool) -> float:
    from baselines.mpo import Trainer
    from baselines.mpo.presets import control_config

    cfg = control_config(num_envs=num_envs, eval_every=0, min_replay_size=steps // 2)
    env = drill if threaded else (lambda: gym.make(drill))
    trainer = Trainer(env, cfg)
    start = time.perf_counter()
    trainer.train(steps, progress=False)
    elapsed = time.perf_counter() - start
    trainer.close()
    return trainer.counters.env_steps / elapsed


def sb3_speed(drill: str, num_envs: int, steps: int, kind: str) -> float:
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecMonitor

    from wrappers import SB3VecEnv

    if kind == "threaded":
        venv = VecMonitor(SB3VecEnv.make(drill, num_envs))
    else:
        cls = DummyVecEnv if kind == "dummy" else SubprocVecEnv
        venv = VecMonitor(cls([lambda: gym.make(drill)] * num_envs))
    model = PPO("MultiInputPolicy", venv, n_steps=max(64, 1024 // num_envs), batch_size=256,
                n_epochs=4, seed=0, device="cpu")
    start = time.perf_counter()
    model.learn(steps)
    elapsed = time.perf_counter() - start
    venv.close()
    return model.num_timesteps / elapsed


def league_speed(matches_per_worker: int, env_steps: int) -> float:
    from baselines.stage3.config import boxhead
    from baselines.stage3.train import Stage3Run

    cfg = boxhead(max_env_steps=env_steps, eval_every_steps=10**9, minutes=60.0,
                  matches_per_worker=matches_per_worker)
    with tempfile.TemporaryDirectory() as workdir:
        run = Stage3Run(cfg, workdir, show_progress=False)
        start = time.perf_counter()
        while run.counters["env_steps"] < env_steps:
            run.play_round()
        elapsed = time.perf_counter() - start
        steps = run.counters["env_steps"]
        run.close()
    return steps / elapsed


def stage1_speed(clips: str, snippet_name: str, steps: int, threaded: bool) -> float:
    from stable_baselines3 import PPO
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    from baselines.mocap.clip import load_clips
    from baselines.stage1.config import recipe
    from baselines.stage1.experts import OBS_CLIP, make_env, training_env

    cfg = recipe()
    t = cfg.track
    snippet = next(s for s in load_clips(clips) if s.name == snippet_name)
    if threaded:
        venv = training_env(snippet, cfg)
    else:
        venv = VecNormalize(DummyVecEnv([lambda: Monitor(make_env(snippet, cfg))] * t.n_envs),
                            norm_obs=True, norm_reward=False, clip_obs=OBS_CLIP, gamma=t.gamma)
    model = PPO("MlpPolicy", venv, n_steps=t.n_steps, batch_size=t.batch_size,
                n_epochs=t.n_epochs, learning_rate=t.learning_rate, gamma=t.gamma, seed=0,
                policy_kwargs={"net_arch": list(t.net_arch), "log_std_init": t.log_std_init},
                device="cpu")
    start = time.perf_counter()
    model.learn(steps)
    elapsed = time.perf_counter() - start
    venv.close()
    return model.num_timesteps / elapsed


def main(argv: list[str] | None = None) -> dict[str, Any]:
    p = argparse.ArgumentParser(prog="benchmarks/trainer_speed.py", description=__doc__)
    p.add_argument("--only", choices=("mpo", "sb3", "league", "stage1"), nargs="*",
                   default=["mpo", "sb3", "league", "stage1"])
    p.add_argument("--clips", default=None, help="clips.npz for the Stage 1 row (else skipped)")
    p.add_argument("--snippet", default="02_01-0", help="Stage 1 snippet name")
    p.add_argument("--stage1-steps", type=int, default=8_192)
    p.add_argument("--drill", default="HumanoidFollow-v0")
    p.add_argument("--num-envs", type=int, nargs="*", default=[2, 4])
    p.add_argument("--mpo-steps", type=int, default=600)
    p.add_argument("--sb3-steps", type=int, default=2_048)
    p.add_argument("--league-steps", type=int, default=12_000)
    p.add_argument("--matches-per-worker", type=int, default=4)
    p.add_argument("--json", default=None)
    args = p.parse_args(argv)
    torch.set_num_threads(1)
    rows: list[dict[str, Any]] = []

    def report(trainer: str, setting: str, before: float, after: float, label: str) -> None:
        row = {"trainer": trainer, "setting": setting, "before": round(before, 1),
               "after": round(after, 1), "ratio": round(after / before, 2),
               "before_is": label, "load": round(os.getloadavg()[0], 2)}
        rows.append(row)
        print(f"{trainer:7s} {setting:26s} before {before:7.1f}  after {after:7.1f} steps/s  "
              f"x{after / before:.2f}  (before = {label}; load {row['load']})", flush=True)

    if "mpo" in args.only:
        for n in args.num_envs:
            report("mpo", f"{args.drill} x{n}", mpo_speed(args.drill, n, args.mpo_steps, False),
                   mpo_speed(args.drill, n, args.mpo_steps, True), "SyncVectorEnv")
    if "sb3" in args.only:
        for n in args.num_envs:
            after = sb3_speed(args.drill, n, args.sb3_steps, "threaded")
            report("sb3-ppo", f"{args.drill} x{n}",
                   sb3_speed(args.drill, n, args.sb3_steps, "dummy"), after, "DummyVecEnv")
            report("sb3-ppo", f"{args.drill} x{n}",
                   sb3_speed(args.drill, n, args.sb3_steps, "subproc"), after, "SubprocVecEnv")
    if "league" in args.only:
        report("league", f"boxhead 1v1, {args.matches_per_worker} matches/worker",
               league_speed(1, args.league_steps),
               league_speed(args.matches_per_worker, args.league_steps), "1 match per round")
    if "stage1" in args.only and args.clips:
        report("stage1", f"{args.snippet} recipe PPO x4",
               stage1_speed(args.clips, args.snippet, args.stage1_steps, False),
               stage1_speed(args.clips, args.snippet, args.stage1_steps, True), "DummyVecEnv")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(rows, f, indent=1)
    return {"rows": rows}


if __name__ == "__main__":
    main()
