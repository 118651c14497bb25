"""Playing an analysed policy and keeping what the knowledge analyses need.

``play(env, policy, ...)`` plays whole games of a football parallel env: the policy (any
``baselines.policy.Policy``) controls the home team (one batch row per player, each with its
own state), the away team is the policy too (self-play, ``opponents=None``) or one policy per
away player (contract 5: ``policy(observation) -> action`` with ``reset()``, e.g. from
``opponent_policies``). Per recorded row ``t`` (the state after ``t`` steps, as in a
:class:`Recording`) it keeps each home player's flat observation, the internal state, the
action distribution and the per-channel values after the policy has seen that observation
(``agent.step``), and optionally the distributions of prior policies stepped on the same
observations (Section 6.2).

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
    PolicyStep,
    env_actions,
    flatten_observation,
    initial_state,
    stack_observations,
    step,
    value_channels,
)
from baselines.analysis.outputs import bar
from baselines.analysis.recorder import RecordingBuilder, env_config
from baselines.analysis.recording import Recording
from baselines.policy import Policy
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


def play(env: Any, agent: Policy, games: int = 1, seed: int = 0,
         opponents: Mapping[str, Callable] | None = None, deterministic: bool = False,
         priors: Mapping[str, Policy] | None = None, show_progress: bool = True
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
    rollouts = []
    games_bar = bar(total=games, desc="games", unit="game", show=show_progress)
    for g in range(games):
        obs, _ = env.reset(seed=seed + g)
        for policy in (opponents or {}).values():
            if callable(getattr(policy, "reset", None)):
                policy.reset()
        builder = RecordingBuilder(agents, team_size, env.control_timestep,
                                   {"env": env_config(env), "seed": seed + g})
        builder.add(env.match_state(), env.pitch())
        state = initial_state(agent, len(controlled))
        prior_states = {k: initial_state(p, team_size) for k, p in priors.items()}
        steps: list[PolicyStep] = []
        flat: list[np.ndarray] = []
        prior_out: dict[str, list[PolicyStep]] = {k: [] for k in priors}
        while True:
            batch = stack_observations([obs[a] for a in controlled])
            out = step(agent, batch, state)
            state = out.state
            steps.append(PolicyStep(out.mean[:team_size], out.std[:team_size], None,
                                    None if out.core is None else out.core[:team_size],
                                    None if out.values is None else out.values[:team_size]))
            home_batch = {k: v[:team_size] for k, v in batch.items()}
            flat.append(flatten_observation(home_batch))
            for k, prior in priors.items():
                dist, prior_states[k] = prior.distribution(home_batch, prior_states[k])
                prior_out[k].append(PolicyStep(np.asarray(dist.mean, np.float64),
                                               np.asarray(dist.std, np.float64), None))
            if not env.agents:
                break
            noise = 0.0 if deterministic else rng.standard_normal(out.mean.shape)
            act = env_actions(agent, out.mean + out.std * noise, batch)
            actions = {a: act[i] for i, a in enumerate(controlled)}
            if opponents is not None:
                actions.update({a: np.asarray(opponents[a](obs[a]), np.float32) for a in away})
            obs, _, _, _, infos = env.step(actions)
            builder.add(env.match_state(), env.pitch(),
                        {a: channels_in(info) for a, info in infos.items()})
        rollouts.append(Rollout(
            recording=builder.build(), players=tuple(range(team_size)),
            observations=np.stack(flat), mean=_stack_steps(steps, "mean"),
            std=_stack_steps(steps, "std"), core=_stack_steps(steps, "core"),
            values=_stack_steps(steps, "values"), channels=value_channels(agent),
            priors={k: (_stack_steps(v, "mean"), _stack_steps(v, "std"))
                    for k, v in prior_out.items()}))
        games_bar.update(1)
    games_bar.close()
    return rollouts


# ----------------------------------------------------------------------- command line
def add_common_arguments(p: argparse.ArgumentParser, time_limit: float | None = 20.0) -> None:
    """``--agent``, ``--out``, env and seed options shared by the knowledge commands."""
    p.add_argument("--agent", required=True,
                   help="a Stage 3 workdir (its top agent by Elo, with its critic), an agent "
                        "or policy file (.json / .safetensors; latent-space agents act "
                        "through their decoder), a baselines.mpo checkpoint (file or folder), "
                        "'init[:SEED]' for a freshly initialised agent, or "
                        "'package.module:factory'")
    p.add_argument("--out", required=True, help="report folder (match-report layout)")
    p.add_argument("--walker", choices=("humanoid", "boxhead"), default=None,
                   help="body of every player (default: the agent's, from its run or policy "
                        "file; else humanoid)")
    p.add_argument("--walker-version", choices=("2019", "2020"), default=None,
                   help="default: the agent's, else the env's")
    if time_limit is not None:
        p.add_argument("--team-size", type=int, default=None,
                       help="players per team (default: the agent's training team size; "
                            "else 2)")
        p.add_argument("--time-limit", type=float, default=time_limit, help="seconds per game")
    p.add_argument("--seed", type=int, default=0)


def env_defaults(args: argparse.Namespace) -> None:
    """Fills ``--walker``, ``--walker-version`` and ``--team-size`` left unset from what the
    agent's files say (``loading.agent_info``)."""
    from baselines.analysis.loading import agent_info

    info = agent_info(args.agent)
    args.walker = args.walker or info.walker or "humanoid"
    args.walker_version = args.walker_version or info.walker_version
    if "team_size" in vars(args):
        args.team_size = args.team_size or info.team_size or 2


def make_env(args: argparse.Namespace, scenario: str = "football") -> Any:
    """The analysis env of the command's arguments (defaults from the agent: ``env_defaults``)."""
    import football_env

    env_defaults(args)
    kwargs: dict[str, Any] = {"walker": args.walker}
    if args.walker_version:
        kwargs["walker_version"] = args.walker_version
    if scenario == "football":
        kwargs.update(team_size=args.team_size, time_limit=args.time_limit)
    return football_env.parallel_env(scenario=scenario, **kwargs)


def open_agent(spec: str, env: Any) -> Policy:
    """``loading.load_agent`` for the env's players. Torch (if loaded) runs single-threaded:
    the analyses step batches of a few observations, where more threads only contend."""
    from baselines.analysis.loading import load_agent

    try:
        import torch

        torch.set_num_threads(1)
    except ModuleNotFoundError:
        pass
    agent = env.possible_agents[0]
    return load_agent(spec, env.observation_space(agent), env.action_space(agent))


def agent_meta(args: argparse.Namespace) -> dict[str, Any]:
    """The report metadata naming the analysed agent: its spec, a label (for a Stage 3 run:
    which agent, its Elo) and the team size it was trained with (None: unknown)."""
    from baselines.analysis.loading import agent_info

    info = agent_info(args.agent)
    return {"agent": args.agent, "agent_label": info.label or args.agent,
            "trained_team_size": info.team_size}


def opponent_policies(spec: str, env: Any, seed: int = 0) -> dict[str, Callable] | None:
    """The away team's policies: ``self`` (None: the agent plays both teams), or a policy
    spec of ``football_env.policies.team_policies`` (contract 5: ``random``, a BoxHead bot
    name, an exported policy file; comma-separated per player)."""
    if spec == "self":
        return None
    return team_policies(spec, env, "away", seed)
