"""Counterfactual policy divergence (paper Section 5 "Counterfactual Policy Divergence").

    CPD(pi, b) = E_{s_b} E_{s_b' | s_b} KL( pi(.|phi0(s_b')) || pi(.|phi0(s_b)) )

``s_b`` is a kick-off state, ``s_b'`` the same state with object ``b`` (the ball, a teammate,
an opponent) re-placed uniformly at random on the pitch. Both are measured at the first step
of the game with the agent's recurrent state drawn at random (the same draw for ``s_b`` and
all its ``s_b'``), so the policies are comparable (the paper's footnote; a feed-forward agent
has no state to draw). Placement goes through ``reset(options=...)``
(``placement.reset_placed``).
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from baselines.analysis.agent import gaussian_kl, initial_state, stack_observations
from baselines.analysis.outputs import (
    agent_line,
    bar,
    figure_path,
    markdown_table,
    save_figure,
    write_analysis,
)
from baselines.analysis.placement import pitch_half_extents, reset_placed
from baselines.policy import Policy

#: Re-placed objects keep at least this distance (m) to every other object.
MIN_GAP = 1.0


@dataclass(frozen=True)
class CPDResult:
    """Per entity: the KL of every (state, re-placement) pair."""

    player: str
    entities: tuple[str, ...]  # "ball", then players by agent name
    roles: tuple[str, ...]  # "ball", "teammate" or "opponent" per entity
    kl: np.ndarray  # (E, S, K) KL per entity, state, re-placement
    recurrent: bool = True  # the policy has a state (drawn at random per kick-off)

    def per_state(self) -> np.ndarray:
        """(E, S) CPD of each entity at each state (mean over re-placements)."""
        return self.kl.mean(-1)

    def summary(self) -> dict[str, dict[str, float]]:
        """Mean and standard error over states per entity, and by role."""
        ps = self.per_state()
        out = {}
        for e, name in enumerate(self.entities):
            x = ps[e]
            out[name] = {"role": self.roles[e], "mean": float(x.mean()),
                         "se": float(x.std(ddof=1) / np.sqrt(len(x))) if len(x) > 1 else 0.0}
        for role in ("teammate", "opponent"):
            rows = [e for e, r in enumerate(self.roles) if r == role]
            if rows:
                x = ps[rows].mean(0)
                out[f"all_{role}s"] = {"role": role, "mean": float(x.mean()),
                                       "se": float(x.std(ddof=1) / np.sqrt(len(x)))
                                       if len(x) > 1 else 0.0}
        return out


def _sample_free(rng: np.random.Generator, half: tuple[float, float], others: np.ndarray,
                 margin: float) -> np.ndarray:
    lim = np.array(half) - margin
    for _ in range(1000):
        xy = rng.uniform(-lim, lim)
        if others.size == 0 or np.min(np.linalg.norm(others - xy, axis=1)) >= MIN_GAP:
            return xy
    raise RuntimeError("no free spot on the pitch for a re-placed object")


def counterfactual_policy_divergence(env: Any, agent: Policy, player: str = "home_0",
                                     states: int = 32, replacements: int = 8, seed: int = 0,
                                     margin: float = 0.5, show_progress: bool = True
                                     ) -> CPDResult:
    """CPD of ``player``'s policy for the ball and every other player of a parallel env.

    Args:
      states: kick-off states ``s_b`` (env seeds ``seed * 100_000 + k``).
      replacements: re-placements ``s_b'`` per state and object.
      margin: re-placed objects stay this far (m) inside the field lines.
    """
    agents = list(env.possible_agents)
    if player not in agents:
        raise ValueError(f"player {player!r} not in {agents}")
    me = agents.index(player)
    team_size = len(agents) // 2
    team = np.arange(len(agents)) // team_size
    others = [i for i in range(len(agents)) if i != me]
    entities = ("ball", *[agents[i] for i in others])
    roles = ("ball", *["teammate" if team[i] == team[me] else "opponent" for i in others])
    rng = np.random.default_rng(seed)
    kl = np.zeros((len(entities), states, replacements))
    recurrent = len(initial_state(agent, 1)) > 0
    for s in bar(range(states), desc="cpd", unit="state", show=show_progress):
        ep_seed = seed * 100_000 + s
        obs, _ = env.reset(seed=ep_seed)
        base = env.match_state()
        half = pitch_half_extents(env)
        state = initial_state(agent, 1, rng)
        ref, _ = agent.distribution(stack_observations([obs[player]]), state)
        ball = np.asarray(base["ball_pos"], float)
        players = np.asarray(base["player_pos"], float)[:, :2]
        for e, name in enumerate(entities):
            for k in range(replacements):
                if name == "ball":
                    xy = _sample_free(rng, half, players, margin)
                    placed = reset_placed(env, ep_seed, ball_pos=(*xy, ball[2]))
                else:
                    i = agents.index(name)
                    rest = np.vstack([np.delete(players, i, axis=0), ball[None, :2]])
                    pos = players.copy()
                    pos[i] = _sample_free(rng, half, rest, margin)
                    placed = reset_placed(env, ep_seed, player_pos=pos)
                out, _ = agent.distribution(stack_observations([placed[player]]), state)
                kl[e, s, k] = float(gaussian_kl(out.mean, out.std, ref.mean, ref.std)[0])
    return CPDResult(player, entities, roles, kl, recurrent)


def plot_cpd(result: CPDResult, path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    summary = result.summary()
    names = list(result.entities)
    means = [summary[n]["mean"] for n in names]
    errs = [summary[n]["se"] for n in names]
    colours = {"ball": "tab:blue", "teammate": "tab:green", "opponent": "tab:red"}
    fig, ax = plt.subplots(figsize=(1.2 * len(names) + 2, 3.5))
    ax.bar(names, np.maximum(means, 1e-12), yerr=errs, color=[colours[r] for r in result.roles])
    if max(means) > 0 and min(m for m in means) > 0:
        ax.set_yscale("log")
    ax.set_ylabel("CPD (nats)")
    ax.set_title(f"Counterfactual policy divergence of {result.player}")
    return save_figure(fig, path)


def write_cpd(result: CPDResult, out_dir: str | Path, meta: dict[str, Any]) -> Path:
    summary = result.summary()
    ball = summary["ball"]["mean"]
    rows = [[name, v["role"], f"{v['mean']:.4g} ± {v['se']:.2g}",
             f"{ball / v['mean']:.3g}" if v["mean"] > 0 else "inf"]
            for name, v in summary.items()]
    figure = plot_cpd(result, figure_path(out_dir, "cpd"))
    state = ("with a random recurrent state" if result.recurrent
             else "(the policy is feed-forward: no recurrent state to draw)")
    md = "\n".join([
        "# Counterfactual policy divergence", "", *agent_line(meta),
        f"Player {result.player}; {result.kl.shape[1]} kick-off states, "
        f"{result.kl.shape[2]} re-placements per object and state; first step of the game "
        f"{state}, paper Section 5. KL(pi(.|s_b') || pi(.|s_b)) in nats, mean ± standard "
        "error over states.", "",
        markdown_table(["Object", "Role", "CPD", "ball CPD / CPD"], rows), "",
        f"![CPD]({figure.name})", ""])
    return write_analysis(out_dir, "cpd", md, {**meta, "player": result.player,
                                              "summary": summary,
                                              "per_state": dict(zip(result.entities,
                                                                    result.per_state()))})


def _run(args: argparse.Namespace) -> None:
    from baselines.analysis.recorder import env_config
    from baselines.analysis.rollout import agent_meta, make_env, open_agent

    env = make_env(args)
    agent = open_agent(args.agent, env)
    result = counterfactual_policy_divergence(env, agent, args.player, args.states,
                                              args.replacements, args.seed)
    print(write_cpd(result, args.out, {**agent_meta(args), "env": env_config(env)}))


def register(subparsers: Any) -> None:
    """Adds the ``cpd`` command."""
    from baselines.analysis.rollout import add_common_arguments

    p = subparsers.add_parser("cpd", help="counterfactual policy divergence per object")
    add_common_arguments(p)
    p.add_argument("--player", default="home_0", help="analysed player")
    p.add_argument("--states", type=int, default=32, help="kick-off states")
    p.add_argument("--replacements", type=int, default=8,
                   help="re-placements per object and state")
    p.set_defaults(fn=_run)
