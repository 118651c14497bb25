"""Learning evidence for ``baselines.mpo``: MPO beside Stable-Baselines3 SAC, same env-step budget.

Both algorithms run in the same invocation (one process each, one torch thread each, in
parallel), are evaluated every ``--eval-every`` env steps with the deterministic policy on the
same evaluation seeds, and their return curves and final returns are printed (and optionally
written as JSON).

    python benchmarks/mpo_learning.py --env Pendulum-v1 --steps 30000
    python benchmarks/mpo_learning.py --env Hopper-v5 --steps 100000 --eval-every 10000
    python benchmarks/mpo_learning.py --env Pendulum-v1 --steps 6000 --lstm  # recurrent path
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import time
from typing import Any

import gymnasium as gym
import numpy as np
import torch

EVAL_SEED = 10_000_000


def evaluate(policy_fn: Any, env: gym.Env, episodes: int) -> float:
    returns = []
    for e in range(episodes):
        obs, _ = env.reset(seed=EVAL_SEED + e)
        done, total = False, 0.0
        while not done:
            obs, r, term, trunc, _ = env.step(policy_fn(obs))
            total += float(r)
            done = term or trunc
        returns.append(total)
    return float(np.mean(returns))


def run_mpo(env_id: str, steps: int, eval_every: int, episodes: int, seed: int,
            lstm: bool) -> dict[str, Any]:
    from baselines.mpo import Trainer
    from baselines.mpo.presets import control_config

    torch.set_num_threads(1)
    extra: dict[str, Any] = {}
    if lstm:
        extra = dict(use_lstm=True, sequence_length=10, sequence_period=5, burn_in=5,
                     lstm_size=128, batch_size=16)
    cfg = control_config(seed=seed, eval_every=eval_every, eval_episodes=episodes, **extra)
    trainer = Trainer(env_id, cfg)
    start = time.time()
    history = trainer.train(steps, progress=False)
    return {"algo": "MPO" + ("-LSTM" if lstm else ""), "curve": history.evals,
            "seconds": time.time() - start, "updates": trainer.counters.learner_steps}


def run_sac(env_id: str, steps: int, eval_every: int, episodes: int, seed: int) -> dict[str, Any]:
    from stable_baselines3 import SAC
    from stable_baselines3.common.callbacks import BaseCallback

    torch.set_num_threads(1)
    eval_env = gym.make(env_id)
    curve: list[tuple[int, float]] = []

    class Eval(BaseCallback):
        def _on_step(self) -> bool:
            if self.num_timesteps % eval_every == 0:
                def act(o: np.ndarray) -> np.ndarray:
                    return self.model.predict(o, deterministic=True)[0]

                curve.append((self.num_timesteps, evaluate(act, eval_env, episodes)))
            return True

    model = SAC("MlpPolicy", gym.make(env_id), seed=seed, verbose=0, device="cpu")
    start = time.time()
    model.learn(steps, callback=Eval())
    return {"algo": "SAC", "curve": curve, "seconds": time.time() - start,
            "updates": int(model.num_timesteps)}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--env", default="Pendulum-v1")
    p.add_argument("--steps", type=int, default=30_000)
    p.add_argument("--eval-every", type=int, default=2_000)
    p.add_argument("--eval-episodes", type=int, default=5)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--lstm", action="store_true", help="recurrent MPO (LSTM, burn-in)")
    p.add_argument("--no-sac", action="store_true")
    p.add_argument("--json", help="write results here")
    args = p.parse_args()

    common = (args.env, args.steps, args.eval_every, args.eval_episodes, args.seed)
    ctx = mp.get_context("spawn")
    with ctx.Pool(1 if args.no_sac else 2) as pool:
        jobs = [pool.apply_async(run_mpo, (*common, args.lstm))]
        if not args.no_sac:
            jobs.append(pool.apply_async(run_sac, common))
        results = [j.get() for j in jobs]

    print(f"\n{args.env}: deterministic return ({args.eval_episodes} episodes) vs env steps")
    steps = sorted({s for r in results for s, _ in r["curve"]})
    print("steps   " + "".join(f"{r['algo']:>12}" for r in results))
    for s in steps:
        row = [dict(r["curve"]).get(s) for r in results]
        print(f"{s:<8}" + "".join(f"{v:12.1f}" if v is not None else " " * 12 for v in row))
    for r in results:
        final = r["curve"][-1][1] if r["curve"] else float("nan")
        print(f"final {r['algo']}: {final:.1f}  ({r['seconds']:.0f}s wall, {r['updates']} updates)")
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"args": vars(args), "results": results}, f, indent=1)


if __name__ == "__main__":
    main()
