"""Overhead of the NPMP latent-action wrapper against the raw env, measured in the same run.

    python benchmarks/npmp_overhead.py [--decoder PATH] [--steps 300]

Without ``--decoder`` it measures the decoder shipped with the package (3x256) and a
paper-size decoder (3x1024, 60-d latent, random weights written to a temporary file;
needs torch); the decoders run in NumPy. For the single-agent drill env and the 2v2
football ParallelEnv (four players, one batched forward), driven by random latents, it
times the wrapped env's steps and, inside them, the wrapped env's own ``step`` (a timing
timer on the inner env's ``step``): the env alone and the wrapper's overhead on the very same
trajectory. (Random latents and random joint actions make different trajectories whose
physics costs differ, so their rates are not the overhead.)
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


def timed_step(env) -> list[float]:
    """Makes ``env.step`` add its seconds to the returned one-element list."""
    inside, step = [0.0], env.step

    def timed(action):
        start = time.perf_counter()
        out = step(action)
        inside[0] += time.perf_counter() - start
        return out

    env.step = timed
    return inside


def split(wrap, make_env, act, steps: int, parallel: bool) -> tuple[float, float]:
    """(env-alone steps/s, wrapper overhead in us per step) of ``wrap(env)``, ``env``'s own
    ``step`` timed inside."""
    inner = make_env()
    inside = timed_step(inner)
    env = wrap(inner)
    env.reset(seed=0)
    start = time.perf_counter()
    for _ in range(steps):
        if parallel:
            env.step({a: act() for a in env.agents})
            done = not env.agents
        else:
            out = env.step(act())
            done = out[2] is True or out[3] is True
        if done:
            env.reset()
    total = time.perf_counter() - start
    return steps / inside[0], (total - inside[0]) / steps * 1e6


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
        for name, path in decoders.items():
            for label, wrap, make, parallel in (
                    (args.drill, NPMPLatentAction, lambda: gym.make(args.drill), False),
                    ("football 2v2", NPMPLatentActionParallel, football_env.parallel_env, True)):
                alone, overhead = split(lambda env, w=wrap, p=path: w(env, p), make,
                                        lambda: rng.standard_normal(60), args.steps, parallel)
                print(f"{label}, {name} decoder: env alone {alone:7.1f} steps/s, wrapper "
                      f"+{overhead:6.0f} us/step -> {1e6 / (1e6 / alone + overhead):7.1f} "
                      f"steps/s ({1 / (1 + overhead * alone / 1e6):.2f} of the env alone)")

if __name__ == "__main__":
    main()
