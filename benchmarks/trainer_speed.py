"""Trainer throughput, in one run: the MPO learner and loop before / after issue 30, and the
trainers on the vector envs before / after issue 14.

Issue 30 (the default, ``--only learner loop``; a few minutes on 2 cores):

* ``learner``: MPO learner updates/s for the Stage 2 drill preset's networks and batch
  (``Stage2Config().mpo``: 256-wide feed-forward encoders, 32 sequences x (5 + 1) steps,
  20 action samples) on ``HumanoidFollow-v0``'s spaces, one torch thread, *before* (the code at
  each ``--before REV``) and *after* (this tree), beside Stable-Baselines3 SAC's gradient step on
  an MLP of the same sizes (actor 3 x 256, twin critics 4 x 256) and batch (160 transitions).
* ``loop``: whole-loop env steps/s (acting, replay, learning; timed once learning has
  started) of ``baselines.mpo.Trainer`` with that preset at its replay ratio (one update per
  env step) on HumanoidFollow-v0 through its joints and through the shipped NPMP decoder, and
  on BoxHead follow: the sync loop and, in trees that have it, the parallel loop
  (``MPOConfig.parallel``) of every *before* tree and of *after*, beside the env alone
  (random actions), at each of ``--replay-ratios``.

"Before" runs in a subprocess on ``git archive REV`` of this repository (default: the commit
before issue 30; several revisions may be given, each row is labelled with its own); "after"
runs in a subprocess on this tree. Each figure is the best of ``--repeats`` runs (the
machine is shared: the load average is printed beside it). Issue 14 rows:
``--only mpo sb3 league stage1``:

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

    python benchmarks/trainer_speed.py                       # issue 30 rows, a few minutes
    python benchmarks/trainer_speed.py --only mpo sb3 league  # issue 14 rows, ~10 min

Prints a table (and ``--json FILE``). Run it on a quiet machine: the threaded columns need
free cores; the load average is printed beside the figures.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import torch

import drills  # noqa: F401  (registers the drill ids)

BEFORE_REV = "cbb8772"  # The last commit before issue 30's learner changes.
REPO = Path(__file__).resolve().parents[1]


# ------------------------------------------------------------------ issue 30 workers
# Each runs in a subprocess whose PYTHONPATH is the tree measured; they use only APIs that
# exist before and after issue 30.
def _drill_env(kind: str) -> gym.Env:
    """HumanoidFollow-v0 through its joints ("joints"), the shipped NPMP decoder ("npmp"),
    or BoxHead follow ("boxhead"), as Stage 2's experts see it."""
    from baselines.stage2.config import Stage2Config
    from baselines.stage2.run import make_drill_env

    decoder = None
    if kind == "npmp":
        from wrappers.npmp import shipped_decoder_path

        decoder = shipped_decoder_path("2019")
    walker = "boxhead" if kind == "boxhead" else "humanoid"
    return make_drill_env("follow", Stage2Config(walker=walker), decoder)


def worker_learner(updates: int) -> dict[str, float]:
    """Updates/s of the drill preset's learner on replayed HumanoidFollow-v0 sequences."""
    import numpy as np

    from baselines.mpo.learner import Learner
    from baselines.mpo.replay import SequenceAdder, SequenceReplay
    from baselines.stage2.config import Stage2Config

    torch.set_num_threads(1)
    cfg = Stage2Config().mpo
    env = _drill_env("joints")
    torch.manual_seed(0)
    learner = Learner(env.observation_space, env.action_space, cfg)
    rng = np.random.default_rng(0)
    adder, replay = SequenceAdder(cfg.stored_length, cfg.sequence_period), SequenceReplay(500)
    obs, _ = env.reset(seed=0)
    for _ in range(300):
        action = env.action_space.sample()
        next_obs, reward, term, trunc, _ = env.step(action)
        for seq in adder.add(obs, (), action, -1.0, np.array([reward], np.float32), 1.0):
            replay.add(seq)
        obs = env.reset()[0] if term or trunc else next_obs
    batches = [replay.sample(cfg.batch_size, rng) for _ in range(updates + 3)]
    for batch in batches[:3]:
        learner.step(batch)
    wall, cpu = time.perf_counter(), time.process_time()
    for batch in batches[3:]:
        learner.step(batch)
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    return {"per_s": updates / wall, "cpu_ms": 1000 * cpu / updates}


def worker_sac(updates: int) -> dict[str, float]:
    """SB3 SAC gradient steps/s: actor 3 x 256, twin critics 4 x 256 (the MPO policy's
    encoder + head and the critic's encoder + head), batch 160 (32 sequences x 5 steps)."""
    import numpy as np
    from stable_baselines3 import SAC
    from stable_baselines3.common.logger import configure

    torch.set_num_threads(1)
    env = gym.wrappers.FlattenObservation(_drill_env("joints"))
    model = SAC("MlpPolicy", env, batch_size=160, learning_starts=0, device="cpu", seed=0,
                policy_kwargs={"net_arch": {"pi": [256] * 3, "qf": [256] * 4}})
    model.set_logger(configure(None, []))
    rng = np.random.default_rng(0)
    dim, adim = env.observation_space.shape[0], env.action_space.shape[0]
    for _ in range(1000):
        model.replay_buffer.add(rng.normal(size=(1, dim)), rng.normal(size=(1, dim)),
                                rng.uniform(-1, 1, size=(1, adim)), np.zeros(1),
                                np.zeros(1), [{}])
    model.train(gradient_steps=3, batch_size=160)
    wall, cpu = time.perf_counter(), time.process_time()
    model.train(gradient_steps=updates, batch_size=160)
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    return {"per_s": updates / wall, "cpu_ms": 1000 * cpu / updates}


def worker_env(kind: str, steps: int) -> dict[str, float]:
    """Env steps/s alone (random actions)."""
    env = _drill_env(kind)
    env.reset(seed=0)
    env.action_space.seed(0)
    start = time.perf_counter()
    for _ in range(steps):
        _, _, term, trunc, _ = env.step(env.action_space.sample())
        if term or trunc:
            env.reset()
    return {"per_s": steps / (time.perf_counter() - start)}


def worker_loop(kind: str, parallel: bool, steps: int, warmup: int,
                replay_ratio: float | None) -> dict[str, float]:
    """Whole-loop env steps/s of the drill preset's Trainer, timed from the first update
    (``warmup`` = min_replay_size env steps) to the last env step, counting only the env
    steps whose updates are made by then (the parallel loop's learner may lag by up to
    ``tolerance_updates``): the rate at which a long run holds the ratio. ``end_s``: what
    ``train`` takes after the last step (the parallel loop's catch-up, the state copied
    back, the learner process stopped); ``lag``: updates owed but not made at the last step."""
    from dataclasses import replace

    from baselines.mpo import Trainer
    from baselines.stage2.config import Stage2Config

    env = _drill_env(kind)
    kw: dict[str, Any] = {"min_replay_size": warmup, "eval_every": 0, "checkpoint_every": 0}
    if replay_ratio is not None:
        kw["replay_ratio"] = replay_ratio
    if parallel:
        kw["parallel"] = True
    cfg = replace(Stage2Config().mpo, **kw)
    trainer = Trainer(lambda: env, cfg, eval_env_fn=lambda: env)
    marks: dict[str, float] = {}

    def mark(t: Any) -> None:
        if t.counters.env_steps == warmup:
            marks["start"] = time.perf_counter()
        marks["last"], marks["view"] = time.perf_counter(), t.counters.learner_steps

    trainer.train(warmup + steps, progress=False, callback=mark)
    end = time.perf_counter() - marks["last"]
    updates = trainer.counters.learner_steps
    trainer.close()
    per_update = cfg.batch_size * cfg.sequence_length / cfg.replay_ratio  # Env steps.
    learned = min(steps, marks["view"] * per_update)
    return {"per_s": learned / (marks["last"] - marks["start"]), "updates": updates,
            "end_s": end, "lag": updates - marks["view"]}


WORKERS = {"learner": worker_learner, "sac": worker_sac, "env": worker_env,
           "loop": worker_loop}


def before_tree(rev: str, folder: Path) -> Path:
    """``git archive REV`` of this repository's packages into ``folder`` (made if absent)."""
    folder.mkdir(parents=True, exist_ok=True)
    archive = subprocess.run(["git", "-C", str(REPO), "archive", rev, "baselines",
                              "football_env", "drills", "wrappers"], capture_output=True,
                             check=True).stdout
    subprocess.run(["tar", "-x", "-C", str(folder)], input=archive, check=True)
    return folder


def measure(tree: Path, name: str, repeats: int, **kwargs: Any) -> dict[str, float]:
    """Best of ``repeats`` runs of worker ``name`` in a subprocess on ``tree``."""
    env = dict(os.environ, PYTHONPATH=str(tree))
    best: dict[str, float] = {}
    for _ in range(repeats):
        out = subprocess.run([sys.executable, __file__, "--worker", name,
                              "--worker-args", json.dumps(kwargs)], env=env, cwd=tree,
                             capture_output=True, text=True)
        if out.returncode != 0:
            raise RuntimeError(f"{name} {kwargs} on {tree} failed:\n{out.stderr[-3000:]}")
        result = json.loads(out.stdout.strip().splitlines()[-1])
        if not best or result["per_s"] > best["per_s"]:
            best = result
    best["load"] = round(os.getloadavg()[0], 2)
    return best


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


def issue30_rows(args: argparse.Namespace, befores: dict[str, Path],
                 rows: list[dict[str, Any]]) -> None:
    """The learner and loop rows (module docstring), printed as they come."""

    def row(**fields: Any) -> None:
        rows.append(fields)
        print("  ".join(f"{k}={v}" for k, v in fields.items()), flush=True)

    trees = [*befores.items(), ("after", REPO)]
    if "learner" in args.only:
        for label, tree in trees:
            r = measure(tree, "learner", args.repeats, updates=args.updates)
            row(kind="learner", code=label, updates_per_s=round(r["per_s"], 1),
                cpu_ms_per_update=round(r["cpu_ms"], 1), load=r["load"])
        r = measure(REPO, "sac", args.repeats, updates=args.updates)
        row(kind="learner", code="sb3-sac", updates_per_s=round(r["per_s"], 1),
            cpu_ms_per_update=round(r["cpu_ms"], 1), load=r["load"])
    if "loop" in args.only:
        for kind in args.envs:
            r = measure(REPO, "env", 1, kind=kind, steps=600)
            row(kind="loop", env=kind, mode="env alone", steps_per_s=round(r["per_s"], 1),
                load=r["load"])
            for ratio in args.replay_ratios:
                # The parallel loop wherever the tree has it (not before issue 30).
                modes = [(mode, label, tree, mode == "parallel") for label, tree in trees
                         for mode in ("sync", "parallel")
                         if mode == "sync" or (tree / "baselines/mpo/parallel.py").exists()]
                for mode, label, tree, parallel in modes:
                    r = measure(tree, "loop", args.repeats, kind=kind, parallel=parallel,
                                steps=args.loop_steps, warmup=args.warmup, replay_ratio=ratio)
                    row(kind="loop", env=kind, mode=f"{mode} {label}", replay_ratio=ratio,
                        steps_per_s=round(r["per_s"], 1), updates=r["updates"],
                        lag=r.get("lag", 0), end_s=round(r.get("end_s", 0.0), 2),
                        load=r["load"])


def main(argv: list[str] | None = None) -> dict[str, Any]:
    p = argparse.ArgumentParser(prog="benchmarks/trainer_speed.py", description=__doc__)
    p.add_argument("--only", choices=("learner", "loop", "mpo", "sb3", "league", "stage1"),
                   nargs="*", default=["learner", "loop"],
                   help="learner, loop: issue 30's rows; mpo, sb3, league, stage1: issue 14's")
    p.add_argument("--before", nargs="+", default=[BEFORE_REV],
                   help="git revisions measured as 'before' (issue 30 rows), each labelled by "
                        "its name; 'none' skips them")
    p.add_argument("--repeats", type=int, default=2, help="runs per figure (the best counts)")
    p.add_argument("--updates", type=int, default=40, help="learner updates timed per run")
    p.add_argument("--loop-steps", type=int, default=300,
                   help="env steps timed per loop run, after --warmup steps")
    p.add_argument("--warmup", type=int, default=200,
                   help="env steps before learning starts (min_replay_size) in the loop rows")
    p.add_argument("--envs", nargs="*", choices=("joints", "npmp", "boxhead"),
                   default=["joints", "npmp", "boxhead"], help="loop rows' follow drills")
    p.add_argument("--replay-ratios", type=float, nargs="*", default=[160.0],
                   help="loop rows' replay ratios (160: the drill preset's one update per "
                        "env step; Acme's default is 32)")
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

    with tempfile.TemporaryDirectory() as folder:
        revs = [] if args.before == ["none"] else args.before
        befores = {rev: before_tree(rev, Path(folder) / rev) for rev in revs}
        issue30_rows(args, befores, rows)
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
    if "--worker" in sys.argv:
        worker = argparse.ArgumentParser()
        worker.add_argument("--worker", choices=sorted(WORKERS))
        worker.add_argument("--worker-args", type=json.loads, default={})
        w = worker.parse_args()
        print(json.dumps(WORKERS[w.worker](**w.worker_args)))
    else:
        main()
