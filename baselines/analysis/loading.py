"""Command-line agent specs -> ``baselines.policy.Policy`` for the knowledge analyses.

``--agent`` takes (``load_agent``):

* a Stage 3 workdir (``baselines.stage3``): its top agent by Elo (``league.json``), read from
  the agent file the run exports at every checkpoint, ``RUN/policies/agent_<i>.json``, which
  carries its multi-channel critic, so per-channel values exist;
* an agent or policy file (``NAME.json`` / ``NAME.safetensors``: a Stage 3 agent, snapshot or
  ``best_agent``, a Stage 2 expert or prior, any exported policy), read by the one loader
  ``baselines.policy.load_policy``; with its critic (and torch) it becomes an
  :class:`~baselines.analysis.agent.MPOPolicy` with values, else a ``NumpyPolicy`` without.
  A latent-space agent keeps its own action space (the analyses read its latent
  distribution) and acts in the env through the decoder its file names;
* a ``baselines.mpo`` Trainer checkpoint (``checkpoint.pt`` or the folder holding it);
* ``init`` / ``init:SEED``: a freshly initialised small LSTM agent, for smoke runs;
* ``package.module:factory``: ``factory(observation_space, action_space)`` returns any policy.

No agent is rebuilt from a training configuration. ``agent_info`` reads, without building
anything, the walker and team size the agent was trained with (the commands' defaults for
``--walker`` and ``--team-size``). Every torch file is read with
``torch.load(weights_only=True)``.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from baselines.analysis.agent import MPOPolicy
from baselines.common.files import MAX_STATE_JSON_BYTES, inside, read_json
from baselines.policy import Policy

RUN_CONFIG, RUN_LEAGUE = "config.json", "league.json"  # baselines.stage3.train's file names
RUN_POLICIES = "policies"  # RUN/policies/agent_<i>.json: every agent's exported file


@dataclass(frozen=True)
class AgentInfo:
    """What an agent spec says of the agent (None: the spec does not say)."""

    kind: str  # "policy_file", "checkpoint", "init" or "factory"
    walker: str | None = None
    walker_version: str | None = None
    team_size: int | None = None
    label: str = ""  # e.g. "agent_2 (Elo 987) of runs/x"
    path: Path | None = None  # the file loaded (a Stage 3 workdir resolves to its agent)


def _read_json(path: Path) -> dict[str, Any]:
    """A JSON object from ``path`` (``files.read_json``: capped, one-line errors)."""
    value = read_json(path, MAX_STATE_JSON_BYTES)
    if not isinstance(value, dict):
        raise ValueError(f"{path}: expected a JSON object, got {type(value).__name__}")
    return value


def _agent_name(path: Path) -> str:
    """``agent_2.7.pt`` / ``agent_2.json`` -> ``agent_2``."""
    return path.name.split(".")[0]


def _is_run(path: Path) -> bool:
    return path.is_dir() and (path / RUN_LEAGUE).is_file() and (path / RUN_CONFIG).is_file()


def top_agent_file(run: str | Path) -> Path:
    """The exported file (``RUN/policies/agent_<i>.json``) of a Stage 3 run's top agent by Elo
    among the agents ``league.json`` names."""
    from baselines.league.elo import top_k

    run = Path(run)
    league = _read_json(run / RUN_LEAGUE)
    names = [_agent_name(inside(run / "agents", f, f"agent file of {run / RUN_LEAGUE}"))
             for f in league.get("agent_files", [])]
    ratings = league.get("elo", {}).get("ratings", {})
    rated = [n for n in names if n in ratings]
    if not rated:
        raise ValueError(f"{run / RUN_LEAGUE} names no rated agents (agent_files "
                         f"{sorted(names)}); has the run checkpointed?")
    best = run / RUN_POLICIES / f"{top_k(ratings, rated, 1)[0][0]}.json"
    if not best.is_file():
        raise FileNotFoundError(f"{best} not found: the run exports every agent there at each "
                                "checkpoint (older runs: analyse RUN/best_agent.json)")
    return best


def agent_info(spec: str) -> AgentInfo:
    """The kind of ``spec`` and what its files say of the agent's walker and team size."""
    if spec == "init" or spec.startswith("init:"):
        return AgentInfo("init", label=spec)
    path = Path(spec)
    label = str(path)
    if _is_run(path):
        run, path = path, top_agent_file(path)
        rating = _read_json(run / RUN_LEAGUE).get("elo", {}).get("ratings", {}).get(
            _agent_name(path))
        elo = f" (Elo {rating:.0f})" if rating is not None else ""
        label = f"{_agent_name(path)}{elo} of {run}"
    if path.suffix in (".json", ".safetensors") and path.is_file():
        from baselines.policy import policy_paths

        meta = _read_json(policy_paths(path)[1])
        version = meta.get("walker_version")
        return AgentInfo("policy_file", meta.get("walker"),
                         None if version is None else str(version), meta.get("team_size"),
                         label, path)
    if path.is_dir() or path.is_file():
        return AgentInfo("checkpoint", label=str(path),
                         path=path / "checkpoint.pt" if path.is_dir() else path)
    return AgentInfo("factory", label=spec)


#: Globals a Trainer checkpoint may hold besides tensors (NumPy arrays of its replay).
_NUMPY_GLOBALS = ("numpy.ndarray", "numpy.dtype", "numpy._core.multiarray._reconstruct",
                  "numpy.core.multiarray._reconstruct")


def load_checkpoint(path: Path) -> dict[str, Any]:
    """``torch.load(weights_only=True)``, allowing only NumPy's array globals."""
    import torch

    unsafe = torch.serialization.get_unsafe_globals_in_checkpoint(path)
    bad = [g for g in unsafe if g not in _NUMPY_GLOBALS and not g.startswith("numpy.dtypes.")]
    if bad:
        raise ValueError(f"{path}: checkpoint holds objects other than tensors and NumPy "
                         f"arrays ({bad}); expected a baselines.mpo or Stage 3 agent file")
    allowed: list[Any] = [getattr(np.dtypes, n) for n in dir(np.dtypes) if n.endswith("DType")]
    for name in unsafe:
        module, _, attr = name.rpartition(".")
        allowed.append(getattr(importlib.import_module(module), attr))
    with torch.serialization.safe_globals(allowed):
        return torch.load(path, weights_only=True, map_location="cpu")


def fresh_mpo_config(observation_space: Any, seed: int = 0) -> Any:
    """The small LSTM football configuration used for freshly initialised agents."""
    from baselines.mpo.football import FOOTBALL_CHANNELS, football_observation_spec
    from baselines.mpo.presets import smoke_config

    return smoke_config(observation_spec=football_observation_spec(observation_space),
                        channels=FOOTBALL_CHANNELS, use_lstm=True, seed=seed)


def _with_weights(path: Path, observation_space: Any, action_space: Any, config: Any,
                  learner: dict[str, Any], where: str) -> MPOPolicy:
    try:
        return MPOPolicy.from_config(observation_space, action_space, config, learner)
    except RuntimeError as error:  # load_state_dict: size mismatch
        raise ValueError(f"{path}: the agent's networks do not fit this env's observations "
                         f"and actions ({where}): {error}") from error


def load_policy_file(path: Path) -> Policy:
    """An agent or policy file through ``baselines.policy.load_policy`` (validated, NumPy); one
    that carries its critic becomes an ``MPOPolicy`` with per-channel values when torch is
    installed."""
    import importlib.util

    from baselines.policy import load_policy

    policy = load_policy(path)
    if policy.has_critic and importlib.util.find_spec("torch") is not None:
        return MPOPolicy.from_policy_file(policy)
    return policy


def load_agent(spec: str, observation_space: Any, action_space: Any) -> Policy:
    """The policy a command-line ``spec`` names (module docstring)."""
    from baselines.common.extras import require

    info = agent_info(spec)
    if info.kind == "init":
        require("torch", "to build a baselines.mpo agent")
        import torch

        seed = int(spec.partition(":")[2] or 0)
        torch.manual_seed(seed)
        return MPOPolicy.from_config(observation_space, action_space,
                                     fresh_mpo_config(observation_space, seed), seed=seed)
    if info.kind == "policy_file":
        return load_policy_file(info.path)
    if info.kind == "checkpoint" and info.path.is_file():
        require("torch", "to load a baselines.mpo checkpoint")
        from baselines.mpo.config import MPOConfig

        ckpt = load_checkpoint(info.path)
        if "theta" in ckpt and "learner" in ckpt:
            raise ValueError(f"{info.path}: a Stage 3 resume checkpoint (private to its run); "
                             f"analyse the run's exported agent files instead: the workdir, "
                             f"or RUN/{RUN_POLICIES}/{_agent_name(info.path)}.json")
        if "config" not in ckpt or "learner" not in ckpt:
            raise ValueError(f"{info.path}: expected a baselines.mpo Trainer checkpoint with "
                             f"'config' and 'learner', got keys {sorted(ckpt)}")
        return _with_weights(info.path, observation_space, action_space,
                             MPOConfig.from_dict(ckpt["config"]), ckpt["learner"],
                             "Trainer checkpoint")
    module, sep, attr = spec.partition(":")
    if info.kind == "factory" and sep and module and attr:
        factory = getattr(importlib.import_module(module), attr)
        return factory(observation_space, action_space)
    raise ValueError(f"agent {spec!r}: expected a Stage 3 workdir, an agent or policy file "
                     "(.json / .safetensors), a baselines.mpo checkpoint (file or folder), "
                     "'init[:SEED]' or 'package.module:factory'")
