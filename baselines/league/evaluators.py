"""The held-out evaluator pool (paper Sec. 4.2 and appendix "Evaluation Agents").

Training never optimises against these players; they only measure Elo. The pool is of
graded skill: ``random`` (the paper's weakest evaluator), the scripted BoxHead bots of
``football_env.bots`` (``chaser``, ``chaser_shooter``, ``defender``) and frozen snapshots of
earlier agents, exported policy files (contract 4). Each evaluator is registered in the pool
by name with a *spec*: a name or file that ``football_env.policies.resolve_policy`` loads
(files act in NumPy, without torch).
"""

from __future__ import annotations

from typing import Any

from baselines.league.match import CallableTeam


def available_evaluators(walker: str) -> list[str]:
    """Built-in evaluators usable with ``walker`` (scripted bots drive BoxHead only)."""
    from football_env import bots

    return ["random", *bots.BOTS] if walker == "boxhead" else ["random"]


def is_snapshot(spec: str) -> bool:
    from football_env.policies import is_policy_file

    return is_policy_file(spec)


def evaluator_team(spec: str, env: Any, seed: int = 0) -> CallableTeam:
    """A team of independent clones of evaluator ``spec`` for ``env`` (a ParallelEnv)."""
    from football_env.policies import resolve_policy

    agent = env.possible_agents[0]
    resolve_policy(spec, env, agent, seed=seed)  # fail here, naming the spec, if it is wrong
    clones = iter(range(1, 1 << 30))
    return CallableTeam(lambda: resolve_policy(spec, env, agent, seed=seed * 101 + next(clones)),
                        name=spec)
