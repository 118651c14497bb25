"""Drill fitness of policies with 95 % intervals: Stage 2 experts beside random baselines.

    python benchmarks/drill_fitness.py --drill follow --walker boxhead \
        --policies runs/s2/follow/expert runs/sb3/policy random --episodes 20
    python benchmarks/drill_fitness.py --drill follow \
        --policies runs/s2/follow/expert random_latents random --episodes 20

Each policy plays ``--episodes`` episodes of the drill seeded ``10_000 + seed + k`` (the
protocol of ``examples/train_drill_sb3.py``'s ``evaluate``, so the numbers compare with its
"eval trained" line), deterministic actions; fitness is the episode's summed
``info["fitness"]`` (paper Sec. 3.3 "Fitness Measure"). A policy is an exported agent file
(``baselines.policy``; one acting in the NPMP latent space is decoded through the decoder its
file names), ``random`` (uniform actions in the drill's own action space: random joint targets
on the humanoid) or ``random_latents`` (AR(1) latents through ``--decoder``, default the shipped
one: the NPMP's random human-like movement). Prints mean fitness [95 % Student-t interval] and
mean return per policy; ``--json FILE`` writes the per-episode values too.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np

import drills  # noqa: F401  (registers the drills)
from baselines.common.files import write_json
from baselines.league.evaluation import t_interval
from baselines.stage2.config import DRILL_IDS

Policy = Callable[[Any], np.ndarray]


def make_policy(name: str, env: gym.Env, decoder: str | None, seed: int) -> Callable[[], Policy]:
    """A factory of fresh per-episode policies for ``name`` (see the module docstring)."""
    rng = np.random.default_rng(seed)
    if name == "random":
        space = env.action_space
        return lambda: (lambda obs: rng.uniform(space.low, space.high).astype(np.float32))
    if name == "random_latents":
        from baselines.stage1.evaluate import random_latent_policy
        from wrappers.npmp import resolve_decoder

        npmp = resolve_decoder(decoder, env.unwrapped)
        return lambda: random_latent_policy(npmp, rng)
    from baselines.policy import load_policy

    policy = load_policy(name)

    def fresh() -> Policy:
        policy.reset()
        if policy.decoder_reference is None:
            return policy
        return lambda obs: policy.decode(policy(obs), obs)

    return fresh


def evaluate(make: Callable[[], Policy], env: gym.Env, episodes: int, seed: int
             ) -> dict[str, list[float]]:
    fitness, returns = [], []
    for k in range(episodes):
        obs, _ = env.reset(seed=10_000 + seed + k)
        policy, done, fit, total = make(), False, 0.0, 0.0
        while not done:
            obs, reward, terminated, truncated, info = env.step(policy(obs))
            fit, total = fit + float(info["fitness"]), total + float(reward)
            done = terminated or truncated
        fitness.append(fit)
        returns.append(total)
    return {"fitness": fitness, "return": returns}


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--drill", choices=sorted(DRILL_IDS), default="follow")
    parser.add_argument("--walker", choices=("humanoid", "boxhead"), default="humanoid")
    parser.add_argument("--policies", nargs="+", required=True,
                        help="agent files (NAME or NAME.json), random, random_latents")
    parser.add_argument("--decoder", default=None,
                        help="decoder of random_latents (default: the shipped one)")
    parser.add_argument("--episodes", type=int, default=20)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", default=None, help="write the per-episode values here")
    args = parser.parse_args(argv)
    env = gym.make(DRILL_IDS[args.drill], walker=args.walker)
    results = {}
    print(f"{args.drill} drill, {args.walker}, {args.episodes} episodes (seeds from "
          f"{10_000 + args.seed}): fitness [95 % interval], return")
    for name in args.policies:
        values = evaluate(make_policy(name, env, args.decoder, args.seed), env, args.episodes,
                          args.seed)
        mean, low, high = t_interval(values["fitness"])
        results[name] = {**values, "fitness_mean": mean, "fitness_interval": [low, high]}
        print(f"  {name:40s} {mean:9.2f} [{low:8.2f}, {high:8.2f}]  "
              f"{np.mean(values['return']):9.2f}")
    env.close()
    if args.json:
        write_json(args.json, {"drill": args.drill, "walker": args.walker,
                               "episodes": args.episodes, "seed": args.seed,
                               "results": results})
        print(f"-> {args.json}")


if __name__ == "__main__":
    from baselines.common.commands import one_line_errors

    with one_line_errors("drill_fitness"):
        main()
