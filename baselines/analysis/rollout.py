"""Playing an analysed agent and keeping what the knowledge analyses need.

``play(env, agent, ...)`` plays whole games of a football parallel env: the agent controls
the home team (one batch row per player, each with its own recurrent state), the away team
is the agent too (self-play, ``opponents=None``) or one policy per away player (contract 5:
``policy(observation) -> action`` with ``reset()``, e.g. from ``opponent_policies``). Per
recorded row ``t`` (the state after ``t`` steps, as in a :class:`Recording`) it keeps each
home player's flat observation, the core state, the action distribution and the per-channel
values after the agent has seen that observation, and optionally the distributions of prior
policies stepped on the same observations (Section 6.2).

Also the command-line pieces every knowledge command shares (``add_common_arguments``,
``make_env``, ``open_agent``).
"""

from __future__ import annotations

import argparse
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from baselines.analysis.agent import (
    AnalysisAgent,
    PolicyStep,
    flatten_observation,
    load_agent,
    stack_observations,
)
from baselines.analysis.outputs import bar
from baselines.analysis.recorder import RecordingBuilder, env_config
from baselines.analysis.recording import Recording
from football_env.policies import team_policies
from football_env.rewards import channels_in


@dataclass
class Rollout:
    """One game. Arrays are indexed (row t, home player p) with rows as ``recording``'s."""

    recording: Recording
    players: tuple[int, ...]  # recording indices of the home players (the analysed ones)
    observations: np.ndarray  # (T, P, F) flat observations (sorted keys)
    mean: np.ndarray  # (T, P, A)
    std: np.ndarray  # (T, P, A)
    core: np.ndarray | None  # (T, P, D)
    values: np.ndarray | None  # (T, P, K) in ``channels`` order
    channels: tuple[str, ...] = ()
    priors: dict[str, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)


def _stack_steps(steps: list[PolicyStep], attr: str) -> np.ndarray | None:
    values = [getattr(s, attr) for s in steps]
    return None if any(v is None for v in values) else np.stack(values)


def play(env: Any, agent: AnalysisAgent, games: int = 1, seed: int = 0,
         opponents: Mapping[str, Callable] | None = None, deterministic: bool = False,
         priors: Mapping[str, AnalysisAgent] | None = None, show_progress: bool = True
         ) -> list[Rollout]:
    """Plays ``games`` games (env seeds ``seed + g``); see the module docstring."""
    agents = list(env.possible_agents)
    team_size = len(agents) // 2
    home, away = agents[:team_size], agents[team_size:]
    controlled = agents if opponents is None else home
    if opponents is not None and set(opponents) != set(away):
        raise ValueError(f"opponents must map every away player {away}, got {sorted(opponents)}")
    rng = np.random.default_rng(seed)
    priors = dict(priors or {})
    out = []
    games_bar = bar(total=games, desc="games", unit="game", show=show_progress)
    for g in range(games):
        obs, _ = env.reset(seed=seed + g)
        for policy in (opponents or {}).values():
            if callable(getattr(policy, "reset", None)):
                policy.reset()
        builder = RecordingBuilder(agents, team_size, env.control_timestep,
                                   {"env": env_config(env), "seed": seed + g})
        builder.add(env.match_state(), env.pitch())
        state = agent.initial_state(len(controlled))
        prior_states = {k: p.initial_state(team_size) for k, p in priors.items()}
        steps: list[PolicyStep] = []
        flat: list[np.ndarray] = []
        prior_out: dict[str, list[PolicyStep]] = {k: [] for k in priors}
        while True:
            batch = stack_observations([obs[a] for a in controlled])
            step = agent.step(batch, state)
            state = step.state
            steps.append(PolicyStep(step.mean[:team_size], step.std[:team_size], None,
                                    None if step.core is None else step.core[:team_size],
                                    None if step.values is None else step.values[:team_size]))
            home_batch = {k: v[:team_size] for k, v in batch.items()}
            flat.append(flatten_observation(home_batch))
            for k, prior in priors.items():
                ps = prior.step(home_batch, prior_states[k])
                prior_states[k] = ps.state
                prior_out[k].append(ps)
            if not env.agents:
                break
            noise = 0.0 if deterministic else rng.standard_normal(step.mean.shape)
            act = np.clip(step.mean + step.std * noise, -1.0, 1.0).astype(np.float32)
            actions = {a: act[i] for i, a in enumerate(controlled)}
            if opponents is not None:
                actions.update({a: np.asarray(opponents[a](obs[a]), np.float32) for a in away})
            obs, _, _, _, infos = env.step(actions)
            builder.add(env.match_state(), env.pitch(),
                        {a: channels_in(info) for a, info in infos.items()})
        out.append(Rollout(
            recording=builder.build(), players=tuple(range(team_size)),
            observations=np.stack(flat), mean=_stack_steps(steps, "mean"),
            std=_stack_steps(steps, "std"), core=_stack_steps(steps, "core"),
            values=_stack_steps(steps, "values"), channels=tuple(agent.channels),
            priors={k: (_stack_steps(v, "mean"), _stack_steps(v, "std"))
                    for k, v in prior_out.items()}))
        games_bar.update(1)
    games_bar.close()
    return out


# ----------------------------------------------------------------------- command line
def add_common_arguments(p: argparse.ArgumentParser, time_limit: float | None = 20.0) -> None:
    """``--agent``, ``--out``, env and seed options shared by the knowledge commands."""
    p.add_argument("--agent", required=True,
                   help="baselines.mpo checkpoint (file or folder), 'init[:SEED]' for a "
                        "freshly initialised agent, or 'package.module:factory'")
    p.add_argument("--out", required=True, help="report folder (match-report layout)")
    p.add_argument("--walker", choices=("humanoid", "boxhead"), default="humanoid")
    p.add_argument("--walker-version", choices=("2019", "2020"), default=None)
    if time_limit is not None:
        p.add_argument("--team-size", type=int, default=2)
        p.add_argument("--time-limit", type=float, default=time_limit, help="seconds per game")
    p.add_argument("--seed", type=int, default=0)


def make_env(args: argparse.Namespace, scenario: str = "football") -> Any:
    import football_env

    kwargs: dict[str, Any] = {"walker": args.walker}
    if args.walker_version:
        kwargs["walker_version"] = args.walker_version
    if scenario == "football":
        kwargs.update(team_size=args.team_size, time_limit=args.time_limit)
    return football_env.parallel_env(scenario=scenario, **kwargs)


def open_agent(spec: str, env: Any) -> AnalysisAgent:
    """``load_agent`` for the env's players. Torch (if loaded) runs single-threaded: the
    analyses step batches of a few observations, where more threads only contend."""
    try:
        import torch

        torch.set_num_threads(1)
    except ModuleNotFoundError:
        pass
    agent = env.possible_agents[0]
    return load_agent(spec, env.observation_space(agent), env.action_space(agent))


def opponent_policies(spec: str, env: Any, seed: int = 0) -> dict[str, Callable] | None:
    """The away team's policies: ``self`` (None: the agent plays both teams), or a policy
    spec of ``football_env.policies.team_policies`` (contract 5: ``random``, a BoxHead bot
    name, an exported policy file; comma-separated per player)."""
    if spec == "self":
        return None
    return team_policies(spec, env, "away", seed)
