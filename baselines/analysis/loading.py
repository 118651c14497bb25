"""Command-line agent specs -> ``baselines.policy.Policy`` for the knowledge analyses.

``--agent`` takes (``load_agent``):

* a Stage 3 workdir (``baselines.stage3``): its top agent by Elo (``league.json``), loaded from
  ``agents/agent_<i>.<n>.pt`` with its multi-channel critic, so per-channel values exist;
* one such agent file, ``RUN/agents/agent_<i>.<n>.pt`` (the run's ``config.json`` rebuilds it);
* an exported policy (``NAME.json`` / ``NAME.safetensors``, e.g. ``RUN/best_agent.json``): a
  ``NumpyPolicy``, without values (it carries no critic);
* a ``baselines.mpo`` Trainer checkpoint (``checkpoint.pt`` or the folder holding it);
* ``init`` / ``init:SEED``: a freshly initialised small LSTM agent, for smoke runs;
* ``package.module:factory``: ``factory(observation_space, action_space)`` returns any policy.

``agent_info`` reads, without building anything, the walker and team size the agent was
trained with (the commands' defaults for ``--walker`` and ``--team-size``). Every torch file
is read with ``torch.load(weights_only=True)``.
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


@dataclass(frozen=True)
class AgentInfo:
    """What an agent spec says of the agent (None: the spec does not say)."""

    kind: str  # "stage3", "policy_file", "checkpoint", "init" or "factory"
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
    """``agent_2.7.pt`` -> ``agent_2``."""
    return path.name.split(".")[0]


def _is_run(path: Path) -> bool:
    return path.is_dir() and (path / RUN_LEAGUE).is_file() and (path / RUN_CONFIG).is_file()


def _run_of(agent_file: Path) -> Path | None:
    """The Stage 3 workdir holding ``RUN/agents/agent_<i>.<n>.pt``, if it is one."""
    run = agent_file.parent.parent
    return run if agent_file.parent.name == "agents" and _is_run(run) else None


def top_agent_file(run: str | Path) -> Path:
    """The file of a Stage 3 run's top agent by Elo (the agents ``league.json`` names)."""
    from baselines.league.elo import top_k

    run = Path(run)
    league = _read_json(run / RUN_LEAGUE)
    files = {_agent_name(Path(f)): inside(run / "agents", f, f"agent file of {run / RUN_LEAGUE}")
             for f in league.get("agent_files", [])}
    ratings = league.get("elo", {}).get("ratings", {})
    rated = [n for n in files if n in ratings]
    if not rated:
        raise ValueError(f"{run / RUN_LEAGUE} names no rated agent files (agent_files "
                         f"{sorted(files)}); has the run checkpointed?")
    best = files[top_k(ratings, rated, 1)[0][0]]
    if not best.is_file():
        raise FileNotFoundError(f"{best} (named by {run / RUN_LEAGUE}) not found")
    return best


def agent_info(spec: str) -> AgentInfo:
    """The kind of ``spec`` and what its files say of the agent's walker and team size."""
    if spec == "init" or spec.startswith("init:"):
        return AgentInfo("init", label=spec)
    path = Path(spec)
    if _is_run(path):
        path = top_agent_file(path)
    if path.suffix == ".pt" and _run_of(path) is not None:
        run = _run_of(path)
        config = _read_json(run / RUN_CONFIG)
        rating = _read_json(run / RUN_LEAGUE).get("elo", {}).get("ratings", {}).get(
            _agent_name(path))
        elo = f" (Elo {rating:.0f})" if rating is not None else ""
        return AgentInfo("stage3", config.get("walker"), config.get("walker_version"),
                         config.get("team_size"), f"{_agent_name(path)}{elo} of {run}", path)
    if path.suffix in (".json", ".safetensors") and path.is_file():
        from baselines.policy import policy_paths

        meta = _read_json(policy_paths(path)[1])
        version = meta.get("walker_version")
        return AgentInfo("policy_file", meta.get("walker"),
                         None if version is None else str(version), meta.get("team_size"),
                         str(path), path)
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


def load_stage3_agent(path: Path, observation_space: Any, action_space: Any) -> MPOPolicy:
    """A Stage 3 agent file (``LeagueAgent.save``) with its critic; the MPO configuration is
    the run's (``config.json``) with the agent's ``theta^h`` applied (its channel weights)."""
    from baselines.league.agent import configure
    from baselines.stage3.config import Stage3Config
    from baselines.stage3.train import mpo_config

    run = _run_of(path)
    if run is None:
        raise ValueError(f"{path}: a Stage 3 agent file must sit in RUN/agents/ beside the "
                         f"run's {RUN_CONFIG} and {RUN_LEAGUE}")
    config = Stage3Config.from_dict(_read_json(run / RUN_CONFIG))
    if config.decoder:
        raise ValueError(f"{run} acts in an NPMP latent space (decoder {config.decoder}); the "
                         "knowledge analyses step the football env's own actions, so they "
                         "take runs without a decoder (BoxHead)")
    state = load_checkpoint(path)
    if "learner" not in state or "theta" not in state:
        raise ValueError(f"{path}: expected a Stage 3 agent file with 'learner' and 'theta', "
                         f"got keys {sorted(state)}")
    mpo = configure(mpo_config(config, observation_space), state["theta"])
    where = f"trained as {config.walker} {config.team_size}v{config.team_size}"
    return _with_weights(path, observation_space, action_space, mpo, state["learner"], where)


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
        from baselines.policy import load_policy

        return load_policy(info.path)
    if info.kind == "stage3":
        require("torch", "to load a Stage 3 agent")
        return load_stage3_agent(info.path, observation_space, action_space)
    if info.kind == "checkpoint" and info.path.is_file():
        require("torch", "to load a baselines.mpo checkpoint")
        from baselines.mpo.config import MPOConfig

        ckpt = load_checkpoint(info.path)
        if "theta" in ckpt and "learner" in ckpt:
            raise ValueError(f"{info.path}: a Stage 3 agent file, which must sit in "
                             f"RUN/agents/ beside the run's {RUN_CONFIG} and {RUN_LEAGUE}")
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
    raise ValueError(f"agent {spec!r}: expected a Stage 3 workdir or RUN/agents/*.pt, an "
                     "exported policy (.json / .safetensors), a baselines.mpo checkpoint (file "
                     "or folder), 'init[:SEED]' or 'package.module:factory'")
