"""Stage 2 population vs. Stable-Baselines3 on BoxHead's follow drill, same env-step budget.

    python -m baselines.stage2 --workdir runs/s2 --walker boxhead --drills follow \
        --population 4 --rounds 4 --steps-per-round 640        # 4 x 4 x 640 = 10240 steps
    python examples/train_drill_sb3.py --env HumanoidFollow-v0 --walker boxhead \
        --timesteps 10240 --out runs/sb3 --eval-episodes 10
    python benchmarks/stage2_follow_boxhead.py --expert runs/s2/follow/expert --episodes 10

This script scores the population's best expert (the exported NumPy policy) with exactly the
protocol of ``examples/train_drill_sb3.py``'s ``evaluate``: deterministic actions, episodes
seeded ``10_000 + seed + k``, fitness = the summed ``info["fitness"]``, so its number is
comparable with that script's "eval trained" fitness line.
"""

from __future__ import annotations

import argparse

import gymnasium as gym
import numpy as np

import drills  # noqa: F401  (registers the drills)
from baselines.policy import load_policy


def evaluate(expert: str, env_id: str, episodes: int, seed: int) -> dict[str, float]:
    policy = load_policy(expert)
    env = gym.make(env_id, walker=policy.metadata["walker"])
    fitness, returns = [], []
    for k in range(episodes):
        obs, _ = env.reset(seed=10_000 + seed + k)
        policy.reset()
        done, fit, total = False, 0.0, 0.0
        while not done:
            obs, reward, terminated, truncated, info = env.step(policy(obs))
            fit, total = fit + info["fitness"], total + reward
            done = terminated or truncated
        fitness.append(fit)
        returns.append(total)
    env.close()
    return {"fitness": float(np.mean(fitness)), "return": float(np.mean(returns))}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--expert", required=True, help="exported expert (NAME or NAME.json)")
    parser.add_argument("--env", default="HumanoidFollow-v0")
    parser.add_argument("--episodes", type=int, default=10)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    scores = evaluate(args.expert, args.env, args.episodes, args.seed)
    print(f"stage2 expert {args.expert}: fitness {scores['fitness']:.3f}, return "
          f"{scores['return']:.3f} over {args.episodes} episode(s)")


if __name__ == "__main__":
    main()
