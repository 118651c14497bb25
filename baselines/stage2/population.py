"""A drill population: MPO experts evolved by PBT on their fitness (paper Sec. 3.1, 3.3).

The single-drill case of Algorithm 1 with the league's PBT functions
(``baselines.league.pbt``): members train in rounds, fitness is the drill's episodic
``info["fitness"]`` sum, and after each round ``evolve`` picks the least fit member as the
child, which inherits a parent's networks and the crossed-over, mutated theta^h: the
learning rates and, with the paper's shaping channels, every channel's alpha and gamma
(``stage2.config.drill_pbt_config``). State (round, fitness history, theta^h) lives in
``population.json`` and every member's MPO checkpoint in ``member_<i>/``, so a killed run
resumes at the last finished member-round (at most one member's round of training is lost).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, replace
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from baselines.common.files import read_json, write_json
from baselines.league.agent import configure
from baselines.league.pbt import evolve, sample_hyperparameters
from baselines.mpo.config import MPOConfig
from baselines.mpo.train import Trainer
from baselines.stage2.config import PopulationConfig, drill_pbt_config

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


def _apply(trainer: Trainer, config: MPOConfig) -> None:
    """Sets the member's theta^h (``config``: its channels' alpha and gamma, learning rates)
    in the learner and in the trainer's config, which its checkpoints record (a resume
    compares it with the member's current hyper-parameters) and which a parallel learner
    process starts from."""
    trainer.config = config
    trainer.learner.set_hyperparameters(config)


class Population:
    """``config.size`` MPO experts on one drill, trained in rounds, resumable from ``folder``."""

    def __init__(self, env: gym.Env, mpo: MPOConfig, config: PopulationConfig,
                 folder: str | Path, seed: int = 0,
                 log: Callable[[str], None] | None = None) -> None:
        self.env, self.config, self.folder = env, config, Path(folder)
        self.log = log or (lambda message: None)
        self.state_path = self.folder / STATE_NAME
        rng = np.random.default_rng(seed)
        self.pbt = config.pbt if config.pbt is not None else drill_pbt_config()
        self.mpo = mpo
        if self.state_path.exists():
            self.state = read_json(self.state_path)
            self._check_state()
        else:
            self.state = {
                "round": 0,
                "hypers": [sample_hyperparameters(self.pbt, rng) for _ in range(config.size)],
                "fitness": [[] for _ in range(config.size)],
                "events": [],
                "rng": rng.bit_generator.state,
            }
        self.rng = np.random.default_rng()
        self.rng.bit_generator.state = self.state["rng"]
        self.members = []
        for i, h in enumerate(self.state["hypers"]):
            cfg = configure(replace(mpo, seed=seed * 1_000 + i), h)
            trainer = Trainer(lambda: env, cfg, checkpoint_dir=self.folder / f"member_{i}",
                              eval_env_fn=lambda: env)
            _apply(trainer, cfg)
            self.members.append(trainer)

    def _check_state(self) -> None:
        """Refuses, in one line naming the file, a ``population.json`` of another theta^h
        (e.g. one written before the shaping channels, which evolved learning rates only)."""
        expected = sorted(s.name for s in self.pbt.specs)
        hypers = self.state.get("hypers") if isinstance(self.state, dict) else None
        if not isinstance(hypers, list) or len(hypers) != self.config.size:
            raise ValueError(f"{self.state_path}: not a population of {self.config.size} "
                             "members; resume with the same --population or use a new workdir")
        found = sorted(hypers[0]) if hypers and isinstance(hypers[0], dict) else []
        if any(not isinstance(h, dict) or sorted(h) != expected for h in hypers):
            hint = (" (written before the shaping channels: resume it with --channels env)"
                    if found == ["critic_lr", "policy_lr"] else "")
            raise ValueError(f"{self.state_path}: members' hyper-parameters {found} are not "
                             f"this run's theta^h {expected}{hint}; or use a new workdir")

    @property
    def done(self) -> bool:
        return self.state["round"] >= self.config.rounds

    def _save(self) -> None:
        self.state["rng"] = self.rng.bit_generator.state
        write_json(self.state_path, self.state)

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
        event = (evolve(fitness, self.state["hypers"], self.pbt, self.rng)
                 if self.config.evolve and len(self.members) > 1 else None)
        if event is not None:
            self._inherit(*event)
        self.state["round"] = r + 1
        self._save()
        self.log(f"round {r + 1}/{self.config.rounds}: fitness "
                 + " ".join(f"{f:.3f}" for f in fitness))
        return fitness

    def _inherit(self, child: int, parent: int, theta: dict[str, float]) -> None:
        """(theta_child, theta^Q_child) <- the parent's; theta^h_child <- ``theta``."""
        c, p = self.members[child], self.members[parent]
        c.learner.load_state_dict(p.learner.state_dict())
        c.actor.load_policy(c.learner.policy_state_dict())
        h = {k: float(v) for k, v in theta.items()}
        self.state["hypers"][child] = h
        _apply(c, configure(c.config, h))  # the loaded optimisers carry the parent's lrs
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
        """Fitness, theta^h and events, with the starting channels and the theta^h specs."""
        best, score = self.best()
        return {"best_member": best, "best_fitness": score, "rounds": self.state["round"],
                "channels": [asdict(c) for c in self.mpo.channels], "pbt": self.pbt.to_dict(),
                "fitness": self.state["fitness"], "hypers": self.state["hypers"],
                "events": self.state["events"],
                "env_steps": sum(m.counters.env_steps for m in self.members)}
