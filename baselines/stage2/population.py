"""A minimal drill population: MPO experts with fitness-based selection (paper Sec. 3.1, 3.3).

This is the single-drill special case of the league's PBT loop kept deliberately small:
members train in rounds, fitness is the drill's episodic ``info["fitness"]`` sum, and after
each round the least fit member inherits a fitter member's parameters with mutated learning
rates. State (round, fitness history, hyper-parameters) lives in ``population.json`` and
every member's MPO checkpoint in ``member_<i>/``, so a killed run resumes at the last
finished member-round (at most one member's round of training is lost).
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from baselines.common.files import atomic_path
from baselines.mpo.config import MPOConfig
from baselines.mpo.train import Trainer
from baselines.stage2.config import PopulationConfig

STATE_NAME = "population.json"


def episode_fitness(trainer: Trainer, env: gym.Env, episodes: int, seed: int) -> float:
    """Mean over episodes of the summed ``info["fitness"]`` of the deterministic policy."""
    totals = []
    for e in range(episodes):
        obs, _ = env.reset(seed=seed + e)
        state, total, done = trainer.actor.initial_state(1), 0.0, False
        while not done:
            batch = {k: v[None] for k, v in obs.items()} if isinstance(obs, dict) else obs[None]
            out = trainer.actor.act(batch, state, deterministic=True)
            state = out.state
            obs, _, terminated, truncated, info = env.step(out.env_action[0])
            total += float(info["fitness"])
            done = terminated or truncated
        totals.append(total)
    return float(np.mean(totals))


def _set_lrs(trainer: Trainer, policy_lr: float, critic_lr: float) -> None:
    for group in trainer.learner.policy_opt.param_groups:
        group["lr"] = policy_lr
    for group in trainer.learner.critic_opt.param_groups:
        group["lr"] = critic_lr


def select_and_mutate(fitness: list[float], rng: np.random.Generator,
                      factors: tuple[float, ...]) -> tuple[int, int, tuple[float, float]] | None:
    """(child, parent, (policy, critic) lr factors): child = least fit, parent uniform among
    members strictly fitter than it; None when nobody is fitter."""
    child = int(np.argmin(fitness))
    fitter = [i for i, f in enumerate(fitness) if f > fitness[child]]
    if not fitter:
        return None
    parent = int(rng.choice(fitter))
    return child, parent, (float(rng.choice(factors)), float(rng.choice(factors)))


class Population:
    """``config.size`` MPO experts on one drill, trained in rounds, resumable from ``folder``."""

    def __init__(self, env: gym.Env, mpo: MPOConfig, config: PopulationConfig,
                 folder: str | Path, seed: int = 0,
                 log: Callable[[str], None] | None = None) -> None:
        self.env, self.config, self.folder = env, config, Path(folder)
        self.log = log or (lambda message: None)
        self.state_path = self.folder / STATE_NAME
        rng = np.random.default_rng(seed)
        low, high = np.log(config.lr_range[0]), np.log(config.lr_range[1])
        if self.state_path.exists():
            self.state = json.loads(self.state_path.read_text())
        else:
            self.state = {
                "round": 0,
                "hypers": [{"policy_lr": float(np.exp(rng.uniform(low, high))),
                            "critic_lr": float(np.exp(rng.uniform(low, high)))}
                           for _ in range(config.size)],
                "fitness": [[] for _ in range(config.size)],
                "events": [],
                "rng": rng.bit_generator.state,
            }
        self.rng = np.random.default_rng()
        self.rng.bit_generator.state = self.state["rng"]
        self.members = []
        for i, h in enumerate(self.state["hypers"]):
            cfg = replace(mpo, seed=seed * 1_000 + i, policy_lr=h["policy_lr"],
                          critic_lr=h["critic_lr"])
            trainer = Trainer(lambda: env, cfg, checkpoint_dir=self.folder / f"member_{i}",
                              eval_env_fn=lambda: env)
            _set_lrs(trainer, h["policy_lr"], h["critic_lr"])
            self.members.append(trainer)

    @property
    def done(self) -> bool:
        return self.state["round"] >= self.config.rounds

    def _save(self) -> None:
        self.state["rng"] = self.rng.bit_generator.state
        with atomic_path(self.state_path) as tmp:
            tmp.write_text(json.dumps(self.state, indent=1))

    def latest_fitness(self) -> list[float]:
        return [f[-1] if f else -np.inf for f in self.state["fitness"]]

    def run_round(self) -> list[float]:
        """Trains every member to the round's step count, scores them, evolves; saves state."""
        r = self.state["round"]
        target = (r + 1) * self.config.steps_per_round
        fitness = []
        for i, trainer in enumerate(self.members):
            if len(self.state["fitness"][i]) <= r:  # Not yet scored this round (resume).
                for adder in trainer.adders:  # train() restarts episodes: drop partial ones.
                    adder.reset()
                trainer.train(target, progress=False)
                score = episode_fitness(trainer, self.env, self.config.eval_episodes,
                                        seed=1_000_000 + 1_000 * r)
                self.state["fitness"][i].append(score)
                self._save()
            fitness.append(self.state["fitness"][i][r])
        if self.config.evolve and len(self.members) > 1:
            choice = select_and_mutate(fitness, self.rng, self.config.mutation_factors)
            if choice is not None:
                self._inherit(*choice)
        self.state["round"] = r + 1
        self._save()
        self.log(f"round {r + 1}/{self.config.rounds}: fitness "
                 + " ".join(f"{f:.3f}" for f in fitness))
        return fitness

    def _inherit(self, child: int, parent: int, factors: tuple[float, float]) -> None:
        c, p = self.members[child], self.members[parent]
        c.learner.load_state_dict(p.learner.state_dict())
        c.actor.load_policy(c.learner.policy_state_dict())
        hp = self.state["hypers"][parent]
        h = {"policy_lr": hp["policy_lr"] * factors[0], "critic_lr": hp["critic_lr"] * factors[1]}
        self.state["hypers"][child] = h
        _set_lrs(c, h["policy_lr"], h["critic_lr"])
        if c.checkpoint_path is not None:
            c.save_checkpoint(c.checkpoint_path)
        self.state["events"].append({"round": self.state["round"], "child": child,
                                     "parent": parent, **h})

    def best(self) -> tuple[int, float]:
        """(index, fitness) of the member with maximal final fitness (paper Sec. 3.3)."""
        fitness = self.latest_fitness()
        i = int(np.argmax(fitness))
        return i, float(fitness[i])

    def summary(self) -> dict[str, Any]:
        best, score = self.best()
        return {"best_member": best, "best_fitness": score, "rounds": self.state["round"],
                "fitness": self.state["fitness"], "hypers": self.state["hypers"],
                "events": self.state["events"],
                "env_steps": sum(m.counters.env_steps for m in self.members)}
