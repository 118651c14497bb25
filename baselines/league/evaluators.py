"""The held-out evaluator pool (paper Sec. 4.2 and appendix "Evaluation Agents").

Training never optimises against these players; they only measure Elo. The pool is of
graded skill: ``random`` (the paper's weakest evaluator), the scripted BoxHead bots of
``football_env.bots`` (``chaser``, ``chaser_shooter``, ``defender``), the trained team the
package ships (``league_boxhead``, BoxHead 1v1) and frozen snapshots of earlier agents,
exported policy files (contract 4). Each evaluator is registered in the pool
by name with a *spec*: a name or file that ``football_env.policies.resolve_policy`` loads
(files act in NumPy, without torch). In the NPMP latent action space (humanoid Stage 3)
``random`` draws latents from N(0, I) (:class:`GaussianLatentRandom`). A comma-separated
spec is a line-up, one evaluator per player (:class:`LineupTeam`).

The bots are fixed players, not fixed code: since issue 29 they get unstuck (back off and
come again when blocked) and slow down later near their targets, so they are stronger
anchors than before; Elo and goal differences measured against them before that change
(docs/league.md, the runs up to the thirteenth) are not comparable with later ones.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from baselines.league.match import CallableTeam


class GaussianLatentRandom:
    """``random`` in an unbounded (NPMP latent) action space: ``z ~ N(0, I)``, the marginal of
    the NPMP's AR(1) prior, so the decoder produces random human-like movement."""

    def __init__(self, size: int, seed: int) -> None:
        self.size, self.rng = size, np.random.default_rng(seed)

    def __call__(self, observation: Any) -> np.ndarray:
        return self.rng.standard_normal(self.size).astype(np.float32)

    def reset(self) -> None:
        """No episode state."""


def available_evaluators(walker: str, team_size: int = 1) -> list[str]:
    """Built-in evaluators usable with ``walker`` in teams of ``team_size``: ``random``, for
    BoxHead the scripted bots, and the shipped trained policies that fit."""
    from football_env import bots
    from football_env.policies import SHIPPED, shipped_policy_fits

    shipped = [name for name in SHIPPED if shipped_policy_fits(name, walker, team_size)]
    return ["random", *(bots.BOTS if walker == "boxhead" else ()), *shipped]


def is_snapshot(spec: str) -> bool:
    from football_env.policies import is_policy_file

    return is_policy_file(spec)


class LineupTeam:
    """A side whose players come from several teams, used in player order and repeated
    (``chaser_shooter,defender`` in 2v2: player 0 the shooter, player 1 the defender)."""

    def __init__(self, teams: Sequence[CallableTeam], name: str = "") -> None:
        self.teams, self.name = list(teams), name
        self._team_of: dict[str, int] = {}

    def reset(self, players: Sequence[str]) -> None:
        self._team_of = {p: i % len(self.teams) for i, p in enumerate(players)}
        for k, team in enumerate(self.teams):
            team.reset([p for p in players if self._team_of[p] == k])

    def __call__(self, observations: Mapping[str, Any]) -> dict[str, np.ndarray]:
        actions: dict[str, np.ndarray] = {}
        for k, team in enumerate(self.teams):
            own = {p: o for p, o in observations.items() if self._team_of[p] == k}
            if own:
                actions.update(team(own))
        return actions


def evaluator_team(spec: str, env: Any, seed: int = 0) -> CallableTeam | LineupTeam:
    """A team of independent clones of evaluator ``spec`` for ``env`` (a ParallelEnv); a
    comma-separated ``spec`` is a line-up (:class:`LineupTeam`), one name per player."""
    from football_env.policies import resolve_policy

    if "," in spec:
        names = [s.strip() for s in spec.split(",") if s.strip()]
        return LineupTeam([evaluator_team(name, env, seed=seed * 31 + k)
                           for k, name in enumerate(names)], name=spec)

    agent = env.possible_agents[0]
    space = env.action_space(agent)
    clones = iter(range(1, 1 << 30))
    if spec == "random" and not np.all(np.isfinite(space.low) & np.isfinite(space.high)):
        size = int(np.prod(space.shape))
        return CallableTeam(lambda: GaussianLatentRandom(size, seed * 101 + next(clones)),
                            name=spec)
    resolve_policy(spec, env, agent, seed=seed)  # fail here, naming the spec, if it is wrong
    return CallableTeam(lambda: resolve_policy(spec, env, agent, seed=seed * 101 + next(clones)),
                        name=spec)
