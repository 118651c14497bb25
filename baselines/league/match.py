"""Matches between two teams of independently acting players (paper Sec. 3.4 matchmaking).

A *team* acts for the players of one side: ``team.reset(players)`` at kick-off, then
``team(observations) -> actions`` with one entry per player of that side. Every player acts
on its own observation only (independent execution: no shared observations or actions);
an agent is "cloned into its team" by giving each of its players its own recurrent state
(:class:`CallableTeam` builds one policy instance per player from a factory, the learning
agents in ``baselines.league.agent`` keep one actor state row per player).

The match outcome comes from the environment's info dicts through :func:`match_result`:
the ``match_result`` key of the final step when the env provides it (contract 1), otherwise
the sign of the final ``score`` difference.

Matchmaking samples pairs uniformly with replacement (:func:`sample_pair`).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

PlayerPolicy = Callable[[Any], np.ndarray]


class Team(Protocol):
    """Acts for the players of one side."""

    def reset(self, players: Sequence[str]) -> None: ...

    def __call__(self, observations: Mapping[str, Any]) -> dict[str, np.ndarray]: ...


class CallableTeam:
    """A team of clones of one per-player policy: ``make_policy()`` is called once per player
    at every kick-off, so each player carries its own state (e.g. an LSTM's)."""

    def __init__(self, make_policy: Callable[[], PlayerPolicy], name: str = "") -> None:
        self.make_policy, self.name = make_policy, name
        self._policies: dict[str, PlayerPolicy] = {}

    def new_policy(self) -> PlayerPolicy:
        """One fresh clone, reset for a kick-off."""
        policy = self.make_policy()
        reset = getattr(policy, "reset", None)
        if callable(reset):
            reset()
        return policy

    def reset(self, players: Sequence[str]) -> None:
        self._policies = {p: self.new_policy() for p in players}

    def __call__(self, observations: Mapping[str, Any]) -> dict[str, np.ndarray]:
        return {p: np.asarray(self._policies[p](o), np.float32) for p, o in observations.items()}


def team_players(env: Any, team: int) -> list[str]:
    """Agent names of team 0 (home) or 1 (away) in ``possible_agents`` order."""
    prefix = ("home_", "away_")[team]
    return [a for a in env.possible_agents if a.startswith(prefix)]


def match_result(info: Mapping[str, Any], team: int) -> int:
    """+1 / 0 / -1: win, draw or loss of ``team`` (0 home, 1 away) from a final-step info."""
    if "match_result" in info and info["match_result"] != 0:
        # Contract 1: the info's agent team gets +1 on a win; callers pass a home agent's info.
        return int(info["match_result"]) * (1 if team == 0 else -1)
    score = info["score"]
    diff = int(score[0]) - int(score[1])
    return int(np.sign(diff)) * (1 if team == 0 else -1)


@dataclass
class MatchOutcome:
    """Result from the home team's side, final score and control steps played."""

    result: int
    score: tuple[int, int]
    steps: int


class StepObserver(Protocol):
    """Called after every control step (e.g. to record transitions for learning)."""

    def __call__(self, observations: Mapping[str, Any], rewards: Mapping[str, float],
                 terminations: Mapping[str, bool], truncations: Mapping[str, bool],
                 infos: Mapping[str, Any]) -> None: ...


def play_match(env: Any, home: Team, away: Team, seed: int | None = None,
               observers: Sequence[StepObserver] = ()) -> MatchOutcome:
    """Plays one episode of ``env`` (a ``FootballParallelEnv``) between two teams."""
    players = (team_players(env, 0), team_players(env, 1))
    observations, infos = env.reset(seed=seed)
    home.reset(players[0])
    away.reset(players[1])
    steps, last_info = 0, infos[players[0][0]]
    while env.agents:
        actions = home({p: observations[p] for p in players[0]})
        actions.update(away({p: observations[p] for p in players[1]}))
        observations, rewards, terms, truncs, infos = env.step(actions)
        for observer in observers:
            observer(observations, rewards, terms, truncs, infos)
        last_info = infos[players[0][0]]
        steps += 1
    score = tuple(int(s) for s in last_info["score"])
    return MatchOutcome(match_result(last_info, 0), score, steps)


def sample_pair(num_agents: int, rng: np.random.Generator) -> tuple[int, int]:
    """Matchmaking: (home, away) agent indices uniform with replacement (self-play included)."""
    if num_agents < 1:
        raise ValueError("matchmaking needs at least one agent")
    i, j = rng.integers(num_agents, size=2)
    return int(i), int(j)
