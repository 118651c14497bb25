"""The held-out evaluator pool (paper Sec. 4.2 and appendix "Evaluation Agents").

Training never optimises against these players; they only measure Elo. The pool is of
graded skill: ``random`` (the paper's weakest evaluator, uniform actions), scripted bots
(BoxHead: the ball chaser; the ``chaser_shooter`` and ``defender`` bots of
``football_env.bots`` when that module is installed) and frozen snapshots of earlier agents,
registered by name and stored as files (``agent.save_policy_snapshot``: safetensors + JSON).

An evaluator *spec* is a built-in name or a path to a snapshot (``.safetensors`` / ``.json``);
:func:`evaluator_team` turns a spec into a team whose players are independent clones.
"""

from __future__ import annotations

import importlib.util
import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from baselines.league.match import CallableTeam, PlayerPolicy

#: Built-in scripted evaluators: ``name -> factory(action_space, rng) -> player policy``.
BUILTIN_EVALUATORS: dict[str, Callable[[Any, np.random.Generator], PlayerPolicy]] = {}


def register_evaluator(name: str,
                       factory: Callable[[Any, np.random.Generator], PlayerPolicy]) -> None:
    """Adds a scripted evaluator under ``name`` (``factory(action_space, rng)``)."""
    BUILTIN_EVALUATORS[name] = factory


def _random(action_space: Any, rng: np.random.Generator) -> PlayerPolicy:
    size = int(np.prod(action_space.shape))
    return lambda observation: rng.uniform(-1.0, 1.0, size).astype(np.float32)


def _chaser(action_space: Any, rng: np.random.Generator) -> PlayerPolicy:
    from baselines.analysis.policies import ball_chaser_policy

    return lambda observation: ball_chaser_policy("", observation, action_space)


register_evaluator("random", _random)
register_evaluator("chaser", _chaser)


def _bots_module() -> Any:
    if importlib.util.find_spec("football_env.bots") is None:
        return None
    return importlib.import_module("football_env.bots")


def available_evaluators(walker: str) -> list[str]:
    """Built-in names usable with ``walker`` (scripted bots drive BoxHead only)."""
    names = ["random"]
    if walker == "boxhead":
        names.append("chaser")
        bots = _bots_module()
        if bots is not None:
            names += [n for n in ("chaser_shooter", "defender") if n not in names]
    return names


def is_snapshot(spec: str) -> bool:
    return spec.endswith((".safetensors", ".json"))


def evaluator_team(spec: str, env: Any, seed: int = 0) -> CallableTeam:
    """A team of clones of evaluator ``spec`` for ``env`` (a ``FootballParallelEnv``)."""
    agent = env.possible_agents[0]
    action_space, observation_space = env.action_space(agent), env.observation_space(agent)
    rng = np.random.default_rng(seed)
    if is_snapshot(spec):
        from baselines.league.agent import SnapshotPlayer, load_policy_snapshot

        path = Path(spec)
        if not path.with_suffix(".json").exists():
            raise FileNotFoundError(f"evaluator snapshot {path.with_suffix('.json')} not found")
        meta = json.loads(path.with_suffix(".json").read_text())
        if meta.get("format") == "humanoid-football-policy":  # contract 4 export
            from baselines.policy import load_policy

            return CallableTeam(lambda: load_policy(path), name=spec)
        policy, _ = load_policy_snapshot(path, observation_space, action_space)
        return CallableTeam(lambda: SnapshotPlayer(policy, action_space), name=spec)
    if spec in BUILTIN_EVALUATORS:
        return CallableTeam(lambda: BUILTIN_EVALUATORS[spec](action_space, rng), name=spec)
    bots = _bots_module()
    if bots is not None and hasattr(bots, "make_bot"):
        return CallableTeam(lambda: bots.make_bot(spec, action_space), name=spec)
    raise KeyError(f"unknown evaluator {spec!r}: use one of {sorted(BUILTIN_EVALUATORS)} or a "
                   "snapshot file (.safetensors + .json)")
