"""Match workers ("actors" of the paper's Fig. 5: they simulate the matches the orchestrator
schedules) and the two runtimes that host them.

A :class:`MatchWorker` owns a vector env of training matches and an evaluation environment.
It receives policy specs (MPO config + weights, ``LeagueAgent.policy_spec``), plays a batch
of training matches between pairs of agents at once (``baselines.league.batch``) and returns
the outcomes with both sides' replay sequences, or plays an evaluation match of one agent
against an evaluator. Learners never run inside a worker.

Runtimes (:func:`make_backend`): ``local`` calls objects in-process; ``ray`` hosts workers and
per-agent learners as Ray actors and runs a round's matches in parallel. Both expose
``create(cls, *args)``, ``call(obj, method, *args)`` and ``map(calls)``; the orchestrator
(``baselines.stage3.train``) is the same code for both.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import torch

from baselines.league.agent import AgentTeam
from baselines.league.batch import MatchReport, play_training_matches
from baselines.league.evaluators import evaluator_team
from baselines.league.match import play_match
from baselines.mpo.actor import Actor
from baselines.mpo.config import MPOConfig


class MatchWorker:
    """Plays matches for the orchestrator.

    ``env_fn(evaluation: bool)`` builds a ParallelEnv (evaluation matches, and the spaces);
    ``training_envs_fn(num_matches)`` builds ``(FootballSelfPlayVectorEnv with autoreset
    disabled, NPMP decoder or None)`` for :meth:`train_matches` (one per batch size, kept).
    """

    def __init__(self, env_fn: Callable[[bool], Any], seed: int = 0,
                 training_envs_fn: Callable[[int], tuple[Any, Any]] | None = None) -> None:
        torch.set_num_threads(1)
        self.eval_env = env_fn(True)
        agent = self.eval_env.possible_agents[0]
        self.observation_space = self.eval_env.observation_space(agent)
        self.action_space = self.eval_env.action_space(agent)
        self.seed = seed
        self.training_envs_fn = training_envs_fn
        self._training_envs: dict[int, tuple[Any, Any]] = {}

    def _actor(self, spec: dict[str, Any], seed: int) -> tuple[Actor, MPOConfig]:
        config = MPOConfig.from_dict(spec["config"])
        actor = Actor(self.observation_space, self.action_space, config, seed=seed)
        actor.load_policy(spec["weights"])
        return actor, config

    def _player(self, spec: dict[str, Any], seed: int) -> tuple[Any, MPOConfig | None]:
        """A learning agent's actor and config from its policy spec, or for a fixed opponent
        (``{"opponent": name}``, e.g. a scripted bot) its team of clones and None."""
        if "opponent" in spec:
            return evaluator_team(spec["opponent"], self.eval_env, seed=seed), None
        return self._actor(spec, seed)

    def train_matches(self, specs: Sequence[dict[str, Any]], pairs: Sequence[tuple[int, int]],
                      seeds: Sequence[int]) -> list[MatchReport]:
        """Recorded matches between agents ``pairs[k] = (home, away)`` (indices into the
        policy ``specs``) with sampled actions, match k reset with ``seeds[k]``, all at once
        (``baselines.league.batch``: one vector env, one batched call per agent and step);
        agent i acts with one actor seeded ``2 * seeds[0] + i``. A spec
        ``{"opponent": name}`` is a fixed opponent (``evaluator_team(name)``) whose side is
        played but not recorded."""
        if self.training_envs_fn is None:
            raise RuntimeError("this MatchWorker has no training_envs_fn: it plays "
                               "evaluation matches only")
        n = len(pairs)
        if n not in self._training_envs:
            self._training_envs[n] = self.training_envs_fn(n)
        envs, decoder = self._training_envs[n]
        actors, configs = zip(*(self._player(spec, 2 * int(seeds[0]) + i)
                                for i, spec in enumerate(specs)), strict=True)
        return play_training_matches(envs, actors, configs, pairs, seeds, decoder)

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
