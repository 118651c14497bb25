"""Train a Stable-Baselines3 agent on a drill, checkpoint it, and evaluate it.

The paper trains drill experts with MPO + PBT in the NPMP latent space (Section 3.3);
this is the plain single-machine baseline on raw joint actions, meant as a working
starting point and an API smoke test, not a reproduction.

    python examples/train_drill_sb3.py --env HumanoidDribble-v0 --timesteps 2000000 \
        --n-envs 8 --shaping velocity_player_to_ball=0.1
    python examples/train_drill_sb3.py --smoke   # a few thousand steps, tiny network (CI)

Writes ``<out>/model.zip`` (atomically: a temporary file, then a rename) every
``--checkpoint-every`` steps and at the end, then prints the evaluation: mean episode
return, the paper's fitness (sum of ``info["fitness"]``), episode length, the share of
episodes in which the ball was touched and each reward channel's episode sum, for the trained
agent and for uniform random actions on the same episodes.

Equal returns are expected when no policy reaches the ball: the ball drills' rewards
(Dribble: ball close to the target) depend on the ball only, which stays where it was
placed until touched; the 3 s ``--smoke`` episodes are too short for a 2048-step agent to
reach it, so trained and random return the same and the printout says so. The shaping
channels (``velocity_player_to_ball``) still show that the two policies act differently.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

import drills
from baselines.common.commands import one_line_errors
from baselines.common.files import atomic_path
from baselines.common.progress import progress
from football_env.rewards import channels_in

with one_line_errors("examples/train_drill_sb3.py"):  # SB3 and torch: the train extra
    from stable_baselines3 import PPO, SAC
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.vec_env import VecEnv, VecMonitor

    from wrappers import SB3VecEnv

ALGORITHMS = {"ppo": PPO, "sac": SAC}


def save_atomically(model, path: Path) -> None:
    """Writes ``path`` through ``baselines.common.files.atomic_path``: never half-written."""
    with atomic_path(path) as tmp, open(tmp, "wb") as f:
        model.save(f)


class ProgressAndCheckpoint(BaseCallback):
    """A progress bar over environment steps, and a checkpoint every ``every`` steps."""

    def __init__(self, total: int, path: Path, every: int):
        super().__init__()
        self.total, self.path, self.every = total, path, every
        self.bar = None
        self._last_saved = 0

    def _on_training_start(self) -> None:
        self.bar = progress(total=self.total, unit="step", desc="training")

    def _on_step(self) -> bool:
        self.bar.update(self.training_env.num_envs)
        if self.num_timesteps - self._last_saved >= self.every:
            save_atomically(self.model, self.path)
            self._last_saved = self.num_timesteps
        return True

    def _on_training_end(self) -> None:
        self.bar.close()


def make_training_envs(env_id: str, n_envs: int, seed: int, shaping: dict[str, float],
                       prior_view: bool, **overrides) -> VecEnv:
    """``n_envs`` drills stepped by native threads in one process (the drill's
    ``vector_entry_point``), as an SB3 ``VecEnv`` with episode statistics; drill i is seeded
    ``seed + i``."""
    venv = VecMonitor(SB3VecEnv.make(env_id, n_envs, shaping_weights=shaping,
                                     prior_view=prior_view, **overrides))
    venv.seed(seed)
    return venv


def make_env(env_id: str, shaping: dict[str, float], prior_view: bool, **overrides):
    """Factory of one evaluation drill with shaping weights, optionally reduced."""
    def factory() -> gym.Env:
        env = gym.make(env_id, shaping_weights=shaping, **overrides)
        return drills.PriorObservation(env) if prior_view else env
    return factory


class RandomAgent:
    """The untrained baseline: uniform random actions (same ``predict`` API as SB3)."""

    def __init__(self, action_space: gym.Space, seed: int):
        self.action_space = action_space
        self.action_space.seed(seed)

    def predict(self, obs, deterministic: bool = True):
        return self.action_space.sample(), None


def evaluate(model, env_fn, episodes: int, seed: int) -> dict:
    """Deterministic episodes: mean return, fitness and length, the share of episodes with a
    ball touch, and the mean episode sum of every reward channel."""
    env = env_fn()
    returns, fitness, lengths, touched = [], [], [], []
    channels: dict[str, list[float]] = {}
    for k in range(episodes):
        obs, _ = env.reset(seed=seed + k)
        done, total, fit, steps, touch = False, 0.0, 0.0, 0, False
        sums: dict[str, float] = {}
        while not done:
            action, _ = model.predict(obs, deterministic=True)
            obs, reward, terminated, truncated, info = env.step(action)
            total, fit, steps = total + reward, fit + info["fitness"], steps + 1
            touch = touch or bool(info.get("touched_ball", False))
            for name, value in channels_in(info).items():
                sums[name] = sums.get(name, 0.0) + float(value)
            done = terminated or truncated
        returns.append(total), fitness.append(fit), lengths.append(steps), touched.append(touch)
        for name, value in sums.items():
            channels.setdefault(name, []).append(value)
    env.close()
    return {"return": float(np.mean(returns)), "fitness": float(np.mean(fitness)),
            "length": float(np.mean(lengths)), "touched": float(np.mean(touched)),
            "channels": {k: float(np.mean(v)) for k, v in channels.items()}}


def parse_shaping(items: list[str]) -> dict[str, float]:
    out = {}
    for item in items:
        name, _, weight = item.partition("=")
        if not weight:
            raise SystemExit(f"--shaping expects name=weight, got {item!r}")
        out[name] = float(weight)
    return out


def main(argv: list[str] | None = None) -> dict[str, float]:
    from football_env.cli import DefaultsHelpFormatter

    parser = argparse.ArgumentParser(prog="examples/train_drill_sb3.py",
                                     description=__doc__.split("\n\n")[0],
                                     formatter_class=DefaultsHelpFormatter)
    parser.add_argument("--env", default="HumanoidDribble-v0", choices=sorted(drills.DRILLS))
    parser.add_argument("--algo", default="ppo", choices=sorted(ALGORITHMS))
    parser.add_argument("--timesteps", type=int, default=1_000_000)
    parser.add_argument("--n-envs", type=int, default=1,
                        help="drills stepped in lock-step by native threads in one process")
    parser.add_argument("--shaping", nargs="*", default=[], metavar="CHANNEL=WEIGHT",
                        help="shaping channels added to the reward")
    parser.add_argument("--prior-view", action="store_true",
                        help="observe only what a transferable drill prior sees")
    parser.add_argument("--out", type=Path, default=Path("runs/drill_sb3"))
    parser.add_argument("--checkpoint-every", type=int, default=100_000)
    parser.add_argument("--eval-episodes", type=int, default=5)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--walker", default="humanoid", choices=["humanoid", "boxhead"],
                        help="boxhead: the paper's simple body, learnable on a 2-core CPU")
    parser.add_argument("--smoke", action="store_true",
                        help="a few thousand steps with a tiny network (CI smoke test)")
    args = parser.parse_args(argv)

    overrides: dict = {"walker": args.walker}
    algo_kwargs: dict = {}
    if args.smoke:
        args.timesteps, args.eval_episodes = 2048, 1
        args.checkpoint_every = min(args.checkpoint_every, 1024)
        overrides["time_limit"] = 3.0
        algo_kwargs["policy_kwargs"] = {"net_arch": [16]}
        if args.algo == "ppo":
            algo_kwargs.update(n_steps=512 // args.n_envs, batch_size=128, n_epochs=2)
        else:
            algo_kwargs.update(learning_starts=256, batch_size=64, buffer_size=4096,
                               train_freq=8)
    env_fn = make_env(args.env, parse_shaping(args.shaping), args.prior_view, **overrides)
    venv = make_training_envs(args.env, args.n_envs, args.seed, parse_shaping(args.shaping),
                              args.prior_view, **overrides)
    model = ALGORITHMS[args.algo]("MultiInputPolicy", venv, seed=args.seed, verbose=0,
                                  device="cpu", **algo_kwargs)
    path = args.out / "model.zip"
    start = time.perf_counter()
    model.learn(args.timesteps,
                callback=ProgressAndCheckpoint(args.timesteps, path, args.checkpoint_every))
    elapsed = time.perf_counter() - start
    save_atomically(model, path)
    venv.close()
    print(f"trained {args.algo} on {args.env}: {model.num_timesteps} steps in {elapsed:.1f} s "
          f"({model.num_timesteps / elapsed:.0f} steps/s); checkpoint {path}")
    reloaded = ALGORITHMS[args.algo].load(path, device="cpu")
    result = evaluate(reloaded, env_fn, args.eval_episodes, seed=10_000 + args.seed)
    baseline = evaluate(RandomAgent(reloaded.action_space, args.seed), env_fn,
                        args.eval_episodes, seed=10_000 + args.seed)
    for name, scores in (("trained", result), ("random", baseline)):
        channels = ", ".join(f"{k} {v:.3f}" for k, v in scores["channels"].items())
        print(f"eval {name:8s} over {args.eval_episodes} episode(s): return "
              f"{scores['return']:.3f}, fitness {scores['fitness']:.3f}, "
              f"length {scores['length']:.0f} steps, ball touched in "
              f"{scores['touched']:.0%} of episodes; channel sums: {channels}")
    if np.isclose(result["return"], baseline["return"]) and not (
            result["touched"] or baseline["touched"]):
        print("note: equal returns because neither policy reached the ball: this drill's "
              "reward depends on the ball alone, which stays put until touched (train longer, "
              "or add shaping such as --shaping velocity_player_to_ball=0.1)")
    return {**result, "random_fitness": baseline["fitness"], "random_return": baseline["return"]}


if __name__ == "__main__":
    main()
