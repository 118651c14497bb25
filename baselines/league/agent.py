"""One population member ``w_j = (theta_j, theta^Q_j, theta^h_j)`` (paper Sec. 3.1).

A :class:`LeagueAgent` owns its own MPO learner (policy, multi-channel critic, targets,
duals, optimisers), its own sequence replay, its hyper-parameters ``theta^h`` and its
counters. It acts for every player of its team in one batched actor call, one recurrent
state row and one replay adder per player (the agent is cloned into its team; each player
acts on its own observation). Checkpoints hold tensors and plain Python values only, written
atomically and read back with ``torch.load(weights_only=True)``; no pickle.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch

from baselines.common.files import atomic_path
from baselines.mpo.actor import Actor, is_bounded
from baselines.mpo.config import MPOConfig, RewardChannel
from baselines.mpo.learner import Learner
from baselines.mpo.networks import PolicyNetwork
from baselines.mpo.priors import PriorPolicy
from baselines.mpo.replay import SequenceAdder, SequenceReplay
from baselines.mpo.train import extract_rewards, updates_due


def _stack(obs_list: Sequence[Any]) -> Any:
    if isinstance(obs_list[0], dict):
        return {k: np.stack([o[k] for o in obs_list]) for k in obs_list[0]}
    return np.stack(obs_list)


def configure(config: MPOConfig, theta: Mapping[str, float]) -> MPOConfig:
    """The agent's ``MPOConfig`` with ``theta^h`` applied (alpha/gamma per channel, lambda,
    beta, learning rates); keys absent from ``theta`` keep the config's value."""
    channels = tuple(
        RewardChannel(c.name, float(theta.get(f"alpha/{c.name}", c.alpha)),
                      float(theta.get(f"gamma/{c.name}", c.gamma)))
        for c in config.channels
    )
    betas = sorted((int(k.split("/")[1]), v) for k, v in theta.items() if k.startswith("beta/"))
    return dataclasses.replace(
        config,
        channels=channels,
        prior_kl_lambda=float(theta.get("lambda", config.prior_kl_lambda)),
        prior_weights=tuple(v for _, v in betas) if betas else config.prior_weights,
        policy_lr=float(theta.get("policy_lr", config.policy_lr)),
        critic_lr=float(theta.get("critic_lr", config.critic_lr)),
    )


class LeagueAgent:
    """An MPO agent of the population with its own replay and hyper-parameters."""

    def __init__(self, name: str, observation_space: gym.Space, action_space: gym.spaces.Box,
                 config: MPOConfig, theta: Mapping[str, float],
                 priors: Sequence[PriorPolicy] = (), seed: int = 0) -> None:
        self.name = name
        self.base_config = config
        self.observation_space, self.action_space = observation_space, action_space
        self.theta: dict[str, float] = dict(theta)
        self.config = configure(config, theta)
        self.learner = Learner(observation_space, action_space, self.config, priors)
        self.actor = Actor(observation_space, action_space, self.config, seed=seed)
        self.actor.load_policy(self.learner.policy_state_dict())
        self.replay = SequenceReplay(config.replay_capacity)
        self.rng = np.random.default_rng(seed)
        self.env_steps = 0
        self.learner_steps = 0
        self.episodes = 0
        self.last_stats: dict[str, float] = {}

    # ------------------------------------------------------------------ hyper-parameters
    def set_hyperparameters(self, theta: Mapping[str, float]) -> None:
        """Applies ``theta^h`` to the learner: channel weights and discounts, prior weights,
        lambda and the optimisers' learning rates."""
        self.theta = dict(theta)
        self.config = configure(self.base_config, theta)
        self.learner.set_hyperparameters(self.config)

    def inherit(self, parent: LeagueAgent) -> None:
        """``(theta_j, theta^Q_j) <- (theta_l, theta^Q_l)``: copies the parent's networks,
        targets, duals and optimiser moments. The child keeps its replay and counters; the
        caller then sets the crossed-over, mutated ``theta^h``."""
        self.inherit_state(parent.learner_state())

    def learner_state(self) -> dict[str, Any]:
        return self.learner.state_dict()

    def inherit_state(self, learner_state: Mapping[str, Any]) -> None:
        """:meth:`inherit` from a parent's :meth:`learner_state` (works across processes)."""
        steps = self.learner.num_steps
        self.learner.load_state_dict(dict(learner_state))
        self.learner.num_steps = steps
        self.set_hyperparameters(self.theta)  # the loaded optimisers carry the parent's lrs
        self.actor.load_policy(self.learner.policy_state_dict())

    # ------------------------------------------------------------------ acting and learning
    def team(self, record: bool = True, deterministic: bool = False) -> AgentTeam:
        """This agent's team acting with its current actor (recording into its own replay;
        add the team's ``steps`` to :attr:`env_steps` after the match)."""
        return AgentTeam(self.actor, self.config, self.replay.add if record else None,
                         deterministic)

    def add_experience(self, sequences: Sequence[dict[str, np.ndarray]], env_steps: int,
                       episodes: int = 1) -> None:
        """Experience collected elsewhere (a match worker) into this agent's replay."""
        for seq in sequences:
            self.replay.add(seq)
        self.env_steps += int(env_steps)
        self.episodes += int(episodes)

    def policy_spec(self, with_critic: bool = False) -> dict[str, Any]:
        """What a match worker needs to act as this agent: config and policy weights (and,
        ``with_critic``, the critic's for an exported agent file)."""
        spec = {"config": self.config.to_dict(), "weights": self.learner.policy_state_dict()}
        if with_critic:
            spec["critic"] = {k: v.detach().clone() for k, v in
                              self.learner.critic.state_dict().items()}
        return spec

    def learn(self) -> dict[str, float]:
        """Runs the learner updates owed by the replay ratio; returns ``updates`` (how many
        ran) with the last update's diagnostics."""
        due = updates_due(self.env_steps, self.config)
        done = 0
        while self.learner_steps < due and len(self.replay) > 0:
            self.last_stats = self.learner.step(self.replay.sample(self.config.batch_size,
                                                                   self.rng))
            self.learner_steps += 1
            done += 1
        if done:
            self.actor.load_policy(self.learner.policy_state_dict())
        return {"updates": float(done), **(self.last_stats if done else {})}

    # ------------------------------------------------------------------ files
    def state_dict(self, with_replay: bool = True) -> dict[str, Any]:
        replay = self.replay.state_dict() if with_replay else None
        if replay is not None:
            replay["data"] = {k: torch.from_numpy(np.ascontiguousarray(v))
                              for k, v in replay["data"].items()}
        return {
            "name": self.name,
            "theta": dict(self.theta),
            "learner": self.learner.state_dict(),
            "replay": replay,
            "counters": {"env_steps": self.env_steps, "learner_steps": self.learner_steps,
                         "episodes": self.episodes},
            "rng": json.dumps(self.rng.bit_generator.state),
            "actor_rng": self.actor.generator.get_state(),
        }

    def load_state_dict(self, state: Mapping[str, Any]) -> None:
        self.learner.load_state_dict(state["learner"])
        self.set_hyperparameters(state["theta"])
        self.actor.load_policy(self.learner.policy_state_dict())
        if state["replay"] is not None:
            replay = dict(state["replay"])
            replay["data"] = {k: v.numpy() for k, v in replay["data"].items()}
            self.replay.load_state_dict(replay)
        c = state["counters"]
        self.env_steps, self.learner_steps = int(c["env_steps"]), int(c["learner_steps"])
        self.episodes = int(c["episodes"])
        self.rng.bit_generator.state = json.loads(state["rng"])
        self.actor.generator.set_state(state["actor_rng"])

    def ping(self) -> bool:
        """Liveness check of a remote (Ray) agent."""
        return True

    def save(self, path: str | Path, with_replay: bool = True) -> None:
        with atomic_path(path) as tmp:
            torch.save(self.state_dict(with_replay), tmp)

    def load(self, path: str | Path) -> None:
        self.load_state_dict(torch.load(path, weights_only=True))

    def save_snapshot(self, path: str | Path, walker: str, walker_version: str,
                      metadata: Mapping[str, Any] | None = None) -> Path:
        """A frozen copy of the policy for the evaluator pool (:func:`save_policy_snapshot`)."""
        return save_policy_snapshot(self.learner.policy, self.action_space, path, walker,
                                    walker_version, metadata)


class AgentTeam:
    """An MPO actor acting for all players of one side: one batched call per step, one
    recurrent state row and one sequence adder per player (the agent cloned into its team).

    With ``record``, :meth:`observe` (a ``play_match`` step observer) cuts each player's
    trajectory into replay sequences and hands them to ``sink``; ``channel_returns`` sums
    each reward channel over the episode, per player.
    """

    def __init__(self, actor: Actor, config: MPOConfig, sink: Any = None,
                 deterministic: bool = False) -> None:
        self.actor, self.config, self.sink = actor, config, sink
        self.deterministic = deterministic
        self.players: list[str] = []

    @property
    def record(self) -> bool:
        return self.sink is not None

    def reset(self, players: Sequence[str]) -> None:
        cfg = self.config
        self.players = list(players)
        self.state = self.actor.initial_state(len(players))
        self.adders = [SequenceAdder(cfg.stored_length, cfg.sequence_period) for _ in players]
        self._pending: Any = None
        self.steps = 0
        self.channel_returns = np.zeros((len(players), cfg.num_channels))

    def __call__(self, observations: Mapping[str, Any]) -> dict[str, np.ndarray]:
        obs = [observations[p] for p in self.players]
        out = self.actor.act(_stack(obs), self.state, deterministic=self.deterministic)
        if self.record:
            self._pending = (obs, [tuple(s[i].numpy() for s in self.state)
                                   for i in range(len(obs))], out)
        self.state = out.state
        return {p: out.env_action[i] for i, p in enumerate(self.players)}

    def observe(self, observations: Mapping[str, Any], rewards: Mapping[str, float],
                terminations: Mapping[str, bool], truncations: Mapping[str, bool],
                infos: Mapping[str, Any]) -> None:
        """Step observer (``play_match``): writes each player's transition to ``sink``."""
        if not self.record or self._pending is None:
            return
        obs, rows, out = self._pending
        cfg = self.config
        for i, p in enumerate(self.players):
            term = bool(terminations[p])
            r = extract_rewards(float(rewards[p]), infos[p], cfg.channels)
            self.channel_returns[i] += r
            seqs = self.adders[i].add(obs[i], rows[i], out.action[i], out.log_prob[i], r,
                                      0.0 if term else 1.0)
            if term or truncations[p]:
                seqs += self.adders[i].end_episode(observations[p],
                                                   [s[i].numpy() for s in out.state])
            for seq in seqs:
                self.sink(seq)
        self.steps += len(self.players)
        self._pending = None


# ---------------------------------------------------------------------- frozen snapshots
def save_policy_snapshot(policy: PolicyNetwork, action_space: gym.spaces.Box, path: str | Path,
                         walker: str, walker_version: str,
                         metadata: Mapping[str, Any] | None = None) -> Path:
    """Freezes ``policy`` as an exported policy file (contract 4: ``NAME.safetensors`` +
    ``NAME.json``, ``baselines.policy.export_policy``), loadable without torch by
    ``baselines.policy.load_policy`` and by ``football_env.policies.resolve_policy``."""
    from baselines.policy import export_policy

    return export_policy(path, policy, action_space, walker=walker,
                         walker_version=walker_version, metadata=dict(metadata or {}))


def load_policy_snapshot(path: str | Path, observation_space: gym.Space,
                         action_space: gym.spaces.Box) -> tuple[PolicyNetwork, dict[str, Any]]:
    """An exported MPO policy file back as a torch ``PolicyNetwork`` (for the prior-KL toward
    an earlier agent): ``(policy, metadata)``. Read by the one loader
    (``baselines.policy.load_policy``: bounds, tensors, forward pass); the file's own
    ``mpo_config`` rebuilds the net."""
    from baselines.policy import load_policy

    source = load_policy(path)
    meta = source.metadata
    if "mpo_config" not in meta:
        raise ValueError(f"{path}: an exported policy without mpo_config (not an MPO agent)")
    size = int(np.prod(action_space.shape))
    if int(meta["action_size"]) != size:
        raise ValueError(f"{path}: acts with {meta['action_size']} actions, the agents it "
                         f"regularises with {size}")
    config = MPOConfig.from_dict(meta["mpo_config"])
    policy = PolicyNetwork(observation_space, size, config, bounded=is_bounded(action_space))
    policy.load_state_dict({k: torch.from_numpy(np.array(v)) for k, v in source.net.t.items()})
    if "std_scale" in meta.get("architecture", {}):
        policy._std_scale = float(meta["architecture"]["std_scale"])
    policy.eval()
    return policy, meta


class PolicyPrior:
    """A frozen policy as a behaviour prior ``mu(.|h)`` for the prior-KL regulariser
    (``baselines.mpo.priors``): the second generation's regularisation toward the best
    first-generation agent (paper Sec. 4.1). Unrolls from a zero recurrent state."""

    def __init__(self, policy: PolicyNetwork) -> None:
        self.policy = policy.requires_grad_(False).eval()

    def __call__(self, observations: Any) -> tuple[torch.Tensor, torch.Tensor]:
        first = observations if isinstance(observations, torch.Tensor) else \
            next(iter(observations.values()))
        mean, std, _ = self.policy(observations, self.policy.initial_state(first.shape[1]))
        return mean, std
