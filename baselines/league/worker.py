"""Match workers ("actors" of the paper's Fig. 5: they simulate the matches the orchestrator
schedules) and the two runtimes that host them.

A :class:`MatchWorker` owns a training and an evaluation environment. It receives policy
specs (MPO config + weights, ``LeagueAgent.policy_spec``), plays a training match between
two agents and returns the outcome with both sides' replay sequences, or plays an evaluation
match of one agent against an evaluator. Learners never run inside a worker.

Runtimes (:func:`make_backend`): ``local`` calls objects in-process; ``ray`` hosts workers and
per-agent learners as Ray actors and runs a round's matches in parallel. Both expose
``create(cls, *args)``, ``call(obj, method, *args)`` and ``map(calls)``; the orchestrator
(``baselines.stage3.train``) is the same code for both.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import torch

from baselines.league.agent import AgentTeam
from baselines.league.evaluators import evaluator_team
from baselines.league.match import play_match
from baselines.mpo.actor import Actor
from baselines.mpo.config import MPOConfig


@dataclass
class MatchReport:
    """A training match: home result, score, control steps, and per side the replay
    sequences, env steps (players x steps) and mean per-channel returns."""

    result: int
    score: tuple[int, int]
    steps: int
    sequences: tuple[list[dict[str, np.ndarray]], list[dict[str, np.ndarray]]]
    env_steps: tuple[int, int]
    channel_returns: tuple[list[float], list[float]] = field(default=([], []))


class MatchWorker:
    """Plays matches for the orchestrator. ``env_fn(evaluation: bool)`` builds an env."""

    def __init__(self, env_fn: Callable[[bool], Any], seed: int = 0) -> None:
        torch.set_num_threads(1)
        self.env = env_fn(False)
        self.eval_env = env_fn(True)
        agent = self.env.possible_agents[0]
        self.observation_space = self.env.observation_space(agent)
        self.action_space = self.env.action_space(agent)
        self.seed = seed

    def _actor(self, spec: dict[str, Any], seed: int) -> tuple[Actor, MPOConfig]:
        config = MPOConfig.from_dict(spec["config"])
        actor = Actor(self.observation_space, self.action_space, config, seed=seed)
        actor.load_policy(spec["weights"])
        return actor, config

    def train_match(self, home: dict[str, Any], away: dict[str, Any], seed: int) -> MatchReport:
        """A recorded match between two agents (sampled actions)."""
        sinks: tuple[list, list] = ([], [])
        teams = []
        for side, spec in enumerate((home, away)):
            actor, config = self._actor(spec, seed * 2 + side)
            teams.append(AgentTeam(actor, config, sinks[side].append))
        out = play_match(self.env, teams[0], teams[1], seed=seed,
                         observers=[teams[0].observe, teams[1].observe])
        return MatchReport(
            out.result, out.score, out.steps, sinks, (teams[0].steps, teams[1].steps),
            tuple(t.channel_returns.mean(0).tolist() for t in teams),
        )

    def eval_match(self, agent: dict[str, Any], evaluator: str, agent_home: bool,
                   seed: int) -> tuple[int, int]:
        """An evaluation match (the agent's mean action); ``(result, goal difference)`` from
        the agent's side."""
        actor, config = self._actor(agent, seed)
        team = AgentTeam(actor, config, sink=None, deterministic=True)
        other = evaluator_team(evaluator, self.eval_env, seed=seed)
        home, away = (team, other) if agent_home else (other, team)
        out = play_match(self.eval_env, home, away, seed=seed)
        sign = 1 if agent_home else -1
        return out.result * sign, (out.score[0] - out.score[1]) * sign

    def ping(self) -> bool:
        return True


class LocalBackend:
    """Everything in this process; ``map`` runs calls one after another."""

    name = "local"

    def create(self, cls: type, *args: Any) -> Any:
        return cls(*args)

    def call(self, obj: Any, method: str, *args: Any) -> Any:
        return getattr(obj, method)(*args)

    def map(self, calls: Sequence[tuple[Any, str, tuple]]) -> list[Any]:
        return [getattr(o, m)(*a) for o, m, a in calls]

    def is_failure(self, error: BaseException) -> bool:
        return False

    def shutdown(self) -> None:
        pass


class RayBackend:
    """Ray actors (``ray.init(address=...)`` for a cluster; a local instance by default).

    ``map`` submits all calls before waiting, so a round's matches run in parallel. A call
    whose actor died raises ``ray.exceptions.RayActorError``; :meth:`is_failure` lets the
    orchestrator recognise it, replace the worker and resubmit the match.
    """

    name = "ray"

    def __init__(self, address: str | None = None, num_cpus: int | None = None) -> None:
        from baselines.common.extras import require

        self.ray = require("ray", "for --backend ray")
        if not self.ray.is_initialized():
            kw: dict[str, Any] = {"address": address} if address else {"num_cpus": num_cpus}
            self.ray.init(include_dashboard=False, ignore_reinit_error=True,
                          log_to_driver=False, **kw)
        self._remote: dict[type, Any] = {}

    def create(self, cls: type, *args: Any) -> Any:
        if cls not in self._remote:
            self._remote[cls] = self.ray.remote(num_cpus=0)(cls)  # CPUs are oversubscribed
        return self._remote[cls].remote(*args)

    def call(self, obj: Any, method: str, *args: Any) -> Any:
        return self.ray.get(getattr(obj, method).remote(*args))

    def map(self, calls: Sequence[tuple[Any, str, tuple]]) -> list[Any]:
        return self.ray.get([getattr(o, m).remote(*a) for o, m, a in calls])

    def is_failure(self, error: BaseException) -> bool:
        return isinstance(error, self.ray.exceptions.RayActorError)  # incl. ActorDiedError

    def shutdown(self) -> None:
        self.ray.shutdown()


def make_backend(name: str, address: str | None = None) -> LocalBackend | RayBackend:
    if name == "local":
        return LocalBackend()
    if name == "ray":
        return RayBackend(address)
    raise ValueError(f"unknown backend {name!r}: use 'local' or 'ray'")
