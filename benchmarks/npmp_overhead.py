"""Overhead of the NPMP latent-action wrapper against the raw env, measured in the same run.

    python benchmarks/npmp_overhead.py [--decoder PATH] [--steps 300]

Without ``--decoder`` it measures the decoder shipped with the package (3x256) and a
paper-size decoder (3x1024, 60-d latent, random weights written to a temporary file;
needs torch); the decoders run in NumPy. Prints steps/s of the raw single-agent drill
env and of the wrapped env, and of the 2v2 football ParallelEnv raw and wrapped (four
players, one batched forward), with the ratios.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

import drills  # noqa: F401
import football_env
from wrappers import NPMPLatentAction, NPMPLatentActionParallel
from wrappers.npmp import shipped_decoder_path


def paper_decoder(folder: Path) -> Path:
    from baselines.npmp.export import decoder_metadata, save_decoder
    from baselines.npmp.model import NPMP
    from football_env.observations import proprioception_keys

    env = football_env.parallel_env()
    keys = list(proprioception_keys(env.game.scene))
    sizes = [int(np.prod(env.observation_space("home_0")[k].shape)) for k in keys]
    model = NPMP(sum(sizes), 855, 56)
    path = folder / "decoder.safetensors"
    save_decoder(model, path, decoder_metadata(model, keys, sizes, env.walker_version,
                                               env.control_timestep))
    return path


def rate(env, act, steps: int) -> float:
    env.reset(seed=0)
    start = time.perf_counter()
    for _ in range(steps):
        out = env.step(act())
        if out[2] is True or out[3] is True:
            env.reset()
    return steps / (time.perf_counter() - start)


def rate_parallel(env, act, steps: int) -> float:
    env.reset(seed=0)
    start = time.perf_counter()
    for _ in range(steps):
        env.step({a: act() for a in env.agents})
        if not env.agents:
            env.reset()
    return steps / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--decoder", type=Path)
    parser.add_argument("--steps", type=int, default=300)
    parser.add_argument("--drill", default="HumanoidFollow-v0")
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    with tempfile.TemporaryDirectory() as tmp:
        decoders = ({"given": args.decoder} if args.decoder else
                    {"shipped": shipped_decoder_path("2019"),
                     "paper-size": paper_decoder(Path(tmp))})
        r_raw = rate(gym.make(args.drill), lambda: rng.uniform(-1, 1, 56), args.steps)
        q_raw = rate_parallel(football_env.parallel_env(), lambda: rng.uniform(-1, 1, 56),
                              args.steps)
        for name, path in decoders.items():
            wrapped = NPMPLatentAction(gym.make(args.drill), path)
            r_npmp = rate(wrapped, lambda: rng.standard_normal(60), args.steps)
            print(f"{args.drill}, {name} decoder: raw {r_raw:7.1f} steps/s, NPMP "
                  f"{r_npmp:7.1f} steps/s, ratio {r_npmp / r_raw:.2f}")
            p_npmp = NPMPLatentActionParallel(football_env.parallel_env(), path)
            q_npmp = rate_parallel(p_npmp, lambda: rng.standard_normal(60), args.steps)
            print(f"football 2v2, {name} decoder: raw {q_raw:7.1f} steps/s, NPMP "
                  f"{q_npmp:7.1f} steps/s, ratio {q_npmp / q_raw:.2f}")


if __name__ == "__main__":
    main()
