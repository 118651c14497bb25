"""The probe task's statistics (paper Section 5 "Probe Task", appendix "Probe Tasks").

* **Probe score**: ``football_env.scenarios.probe_outcome`` of episodes in which the agent
  plays the home team (passer ``home_0``, receiver ``home_1``) against an evaluator.
* **Pass-value correlation** (PVC) of the passer and the receiver:
  ``corr(Q_scoring(s_0, a_0), I_ball-to-receiver(s_0))`` per probe kick-off, over ball
  velocities that take the ball into the forward-left or forward-right quadrant (from the
  passer's perspective, home attacks +x) within one second, and ``a_0 ~ pi``; averaged over
  kick-offs. ``I`` is 1 when the ball's y velocity has the sign of the receiver's y.
  The kick-off is observed with the agent's kick-off (zero) recurrent state.
  Needs per-channel values (the policy's optional ``values``); without them the command
  reports the probe score only, saying why.
* **Value maps** (Figure 7D): the passer's and the receiver's scoring value with the ball
  placed at each point of a grid over the pitch (the ball at rest, everything else as at
  the kick-off).

The probe is 2v2. An agent trained 1v1 (a BoxHead Stage 3 run's default) is cloned into the
probe's home team when it accepts 2v2 observations: the MPO networks' player attention is
order- and count-invariant, so it does, but its teammate encoder never saw a teammate in
training (the report says so). An agent that does not accept them is refused with the reason.
"""

from __future__ import annotations

import argparse
import sys
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from baselines.analysis.agent import initial_state, stack_observations, step, value_channels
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

PASSER, RECEIVER = "home_0", "home_1"


def _channel(agent: Policy, channel: str) -> int:
    channels = value_channels(agent)
    if channel not in channels:
        raise ValueError(f"the agent has no {channel!r} value channel (channels: "
                         f"{channels}); the pass-value analysis needs per-channel values")
    return channels.index(channel)


def _values(agent: Policy, obs: dict[str, Any], k: int) -> np.ndarray:
    """(2,) value of channel ``k`` for passer and receiver at a kick-off observation."""
    out = step(agent, stack_observations([obs[PASSER], obs[RECEIVER]]), initial_state(agent, 2))
    if out.values is None:
        raise ValueError("the agent returned no values")
    return np.asarray(out.values)[:, k]


def check_probe_agent(env: Any, agent: Policy) -> None:
    """Raises ``ValueError`` (with the reason) when ``agent`` cannot act as the probe's
    passer and receiver: the probe is 2v2 and needs a policy that accepts 2v2 observations."""
    obs, _ = env.reset(seed=0)
    try:
        agent.distribution(stack_observations([obs[PASSER], obs[RECEIVER]]),
                           initial_state(agent, 2))
    except (KeyError, ValueError, RuntimeError, IndexError) as error:
        raise ValueError(f"the probe task is 2v2 (passer and receiver) and this agent does "
                         f"not accept its observations ({error}); the probe needs an agent "
                         "trained with team_size >= 2 or one whose player encoders accept "
                         "any number of players") from error


def ball_velocities(rng: np.random.Generator, count: int, speed: tuple[float, float] = (3.0, 10.0),
                    angle: tuple[float, float] = (10.0, 80.0)) -> np.ndarray:
    """(count, 2) forward (+x) ball velocities, alternately to the left and the right, at
    ``angle`` degrees from +x and ``speed`` m/s: one second later the ball is in the forward-
    left or forward-right quadrant of the passer."""
    side = np.where(np.arange(count) % 2 == 0, 1.0, -1.0)
    theta = np.radians(rng.uniform(*angle, count)) * side
    s = rng.uniform(*speed, count)
    return np.stack([s * np.cos(theta), s * np.sin(theta)], axis=1)


def _corr(x: np.ndarray, y: np.ndarray) -> float:
    if np.std(x) == 0 or np.std(y) == 0:
        return float("nan")
    return float(np.corrcoef(x, y)[0, 1])


@dataclass(frozen=True)
class PassValueResult:
    values: np.ndarray  # (E, V, 2) scoring value of passer, receiver per kick-off, velocity
    towards: np.ndarray  # (E, V) bool, I_ball-to-receiver
    velocities: np.ndarray  # (E, V, 2)

    def per_episode(self) -> np.ndarray:
        """(E, 2) PVC of passer and receiver per kick-off (NaN where the value is constant)."""
        return np.array([[_corr(self.values[e, :, r], self.towards[e].astype(float))
                          for r in range(2)] for e in range(len(self.values))])

    def summary(self) -> dict[str, dict[str, float]]:
        pe = self.per_episode()
        out = {}
        for r, role in enumerate(("passer", "receiver")):
            x = pe[:, r][np.isfinite(pe[:, r])]
            out[role] = {"pvc": float(x.mean()) if x.size else float("nan"),
                         "se": float(x.std(ddof=1) / np.sqrt(x.size)) if x.size > 1 else 0.0,
                         "episodes": int(x.size)}
        return out


def pass_value_correlation(env: Any, agent: Policy, episodes: int = 16,
                           velocities: int = 8, seed: int = 0, channel: str = "scoring",
                           angle: tuple[float, float] = (10.0, 80.0),
                           show_progress: bool = True) -> PassValueResult:
    """PVC on ``episodes`` probe kick-offs (env seeds ``seed * 100_000 + e``) of a probe env."""
    k = _channel(agent, channel)
    rng = np.random.default_rng(seed)
    vals = np.zeros((episodes, velocities, 2))
    towards = np.zeros((episodes, velocities), bool)
    vels = np.zeros((episodes, velocities, 2))
    for e in bar(range(episodes), desc="pass value", unit="kick-off",
                 show=show_progress):
        ep_seed = seed * 100_000 + e
        env.reset(seed=ep_seed)
        receiver_y = float(env.match_state()["player_pos"][1, 1])
        vels[e] = ball_velocities(rng, velocities, angle=angle)
        for v in range(velocities):
            obs = reset_placed(env, ep_seed, ball_vel=vels[e, v])
            vals[e, v] = _values(agent, obs, k)
            towards[e, v] = np.sign(vels[e, v, 1]) == np.sign(receiver_y)
    return PassValueResult(vals, towards, vels)


def value_map(env: Any, agent: Policy, seed: int = 0, nx: int = 24, ny: int = 16,
              channel: str = "scoring", show_progress: bool = True
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
    """Scoring value of passer and receiver with the ball at each grid point: returns the
    (ny, nx, 2) values, the x and y grid and the kick-off ``match_state``."""
    k = _channel(agent, channel)
    env.reset(seed=seed)
    base = env.match_state()
    hl, hw = pitch_half_extents(env)
    xs, ys = np.linspace(-hl + 0.5, hl - 0.5, nx), np.linspace(-hw + 0.5, hw - 0.5, ny)
    out = np.zeros((ny, nx, 2))
    z = float(base["ball_pos"][2])
    for j in bar(range(ny), desc="value map", unit="row", show=show_progress):
        for i in range(nx):
            obs = reset_placed(env, seed, ball_pos=(xs[i], ys[j], z))
            out[j, i] = _values(agent, obs, k)
    return out, xs, ys, base


def probe_scores(env: Any, agent: Policy, episodes: int = 16, seed: int = 0,
                 opponent: str = "random", show_progress: bool = True) -> list[Any]:
    """``ProbeOutcome`` of ``episodes`` probe games against the ``opponent`` evaluator."""
    from baselines.analysis.rollout import opponent_policies, play
    from football_env.scenarios import probe_outcome

    games = play(env, agent, episodes, seed=seed, opponents=opponent_policies(opponent, env, seed),
                 show_progress=show_progress)
    return [probe_outcome(g.recording.touch, g.recording.ball_vel,
                          float(g.recording.player_pos[0, 1, 1])) for g in games]


def plot_value_maps(values: np.ndarray, xs: np.ndarray, ys: np.ndarray,
                    base: dict[str, Any], path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(12, 4.2))
    extent = (xs[0], xs[-1], ys[0], ys[-1])
    players = np.asarray(base["player_pos"])[:, :2]
    for r, (ax, role) in enumerate(zip(axes, ("passer (home_0)", "receiver (home_1)"),
                                       strict=True)):
        im = ax.imshow(values[:, :, r], origin="lower", extent=extent, cmap="RdYlGn",
                       aspect="equal")
        fig.colorbar(im, ax=ax, fraction=0.03, label="scoring value")
        ax.scatter(players[:2, 0], players[:2, 1], c="tab:blue", edgecolors="white", s=60)
        ax.scatter(players[2:, 0], players[2:, 1], c="tab:red", edgecolors="white", s=60)
        ax.annotate("1", players[0], color="white", ha="center", va="center", fontsize=7)
        ax.annotate("2", players[1], color="white", ha="center", va="center", fontsize=7)
        ax.scatter(*np.asarray(base["ball_pos"])[:2], c="black", s=20, marker="o")
        ax.set_title(f"Value of the {role} over future ball positions")
        ax.set_xlabel("x (m), home attacks +x")
    return save_figure(fig, path)


def write_probe(result: PassValueResult | None, outcomes: list[Any], out_dir: str | Path,
                value_figure: Path | None, meta: dict[str, Any], notes: Sequence[str] = ()
                ) -> Path:
    """``probe.md`` / ``probe.json`` (``result`` None: no pass-value part; ``notes`` are
    added as paragraphs, e.g. why a part was skipped)."""
    scores = np.array([o.score for o in outcomes], float)
    reasons = Counter(o.reason for o in outcomes)
    ps = {"mean": float(scores.mean()) if scores.size else float("nan"),
          "se": float(scores.std(ddof=1) / np.sqrt(scores.size)) if scores.size > 1 else 0.0,
          "episodes": int(scores.size), "reasons": dict(reasons)}
    md = ["# Probe task", "", *agent_line(meta),
          f"Probe score over {ps['episodes']} episodes against `{meta.get('opponent')}`: "
          f"**{ps['mean']:.3f} ± {ps['se']:.3f}** (1: the passer kicks to the receiver's "
          f"wing, 0: away from it, 0.5: neutral). Outcomes: "
          + ", ".join(f"{k} {v}" for k, v in sorted(reasons.items())) + ".", ""]
    for note in notes:
        md += [note, ""]
    data: dict[str, Any] = {**meta, "probe_score": ps, "notes": list(notes)}
    if result is not None:
        summary = result.summary()
        rows = [[role, f"{v['pvc']:.3f} ± {v['se']:.3f}", v["episodes"]]
                for role, v in summary.items()]
        md += [f"Pass-value correlation ({result.values.shape[1]} ball velocities per kick-off "
               f"into the forward quadrants, {result.values.shape[0]} kick-offs; mean ± "
               "standard error over kick-offs with a non-constant value):", "",
               markdown_table(["Role", "PVC", "kick-offs"], rows), ""]
        data |= {"pass_value_correlation": summary, "per_episode_pvc": result.per_episode()}
    if value_figure is not None:
        md += [f"![Value maps]({value_figure.name})", ""]
    return write_analysis(out_dir, "probe", "\n".join(md), data)


def probe_notes(agent: Policy, trained_team_size: int | None) -> list[str]:
    """What the probe report must say of ``agent``: a 1v1 agent cloned into the 2v2 probe,
    values missing."""
    notes = []
    if trained_team_size is not None and trained_team_size < 2:
        notes.append(f"The agent was trained {trained_team_size}v{trained_team_size}: it is "
                     "cloned into the probe's 2v2 home team (its player attention accepts any "
                     "number of players), but its teammate encoder never saw a teammate in "
                     "training, so it cannot be expected to pass to the receiver.")
    if "scoring" not in value_channels(agent):
        notes.append("The agent has no per-channel values (its file carries no critic), so "
                     "the pass-value correlation and the value maps are skipped; analyse "
                     "an agent file with its critic (`--agent RUN_DIR` or "
                     "`RUN_DIR/policies/agent_<i>.json`) for them.")
    return notes


def _run(args: argparse.Namespace) -> None:
    from baselines.analysis.rollout import agent_meta, make_env, open_agent

    env = make_env(args, scenario="probe")
    agent = open_agent(args.agent, env)
    try:
        check_probe_agent(env, agent)
    except ValueError as error:
        raise SystemExit(f"probe: {error}") from error
    meta = {**agent_meta(args), "opponent": args.opponent, "walker": args.walker}
    notes = probe_notes(agent, meta["trained_team_size"])
    has_values = "scoring" in value_channels(agent)
    result = (pass_value_correlation(env, agent, args.kickoffs, args.velocities, args.seed)
              if has_values else None)
    outcomes = probe_scores(env, agent, args.episodes, args.seed, args.opponent)
    figure = None
    if has_values and args.grid > 1:
        values, xs, ys, base = value_map(env, agent, args.seed, args.grid,
                                         max(2, int(round(args.grid * 0.73))))
        figure = plot_value_maps(values, xs, ys, base, figure_path(args.out, "probe_value_maps"))
    for note in notes:
        print(f"probe: {note}", file=sys.stderr)
    print(write_probe(result, outcomes, args.out, figure, meta, notes))


def register(subparsers: Any) -> None:
    """Adds the ``probe`` command."""
    from baselines.analysis.rollout import add_common_arguments

    p = subparsers.add_parser("probe", help="probe score, pass-value correlation, value maps")
    add_common_arguments(p, time_limit=None)
    p.add_argument("--episodes", type=int, default=16, help="probe games for the probe score")
    p.add_argument("--kickoffs", type=int, default=16, help="kick-offs for the PVC")
    p.add_argument("--velocities", type=int, default=8, help="ball velocities per kick-off")
    p.add_argument("--opponent", default="random",
                   help="evaluator: random, a BoxHead bot, an exported policy file, or self")
    p.add_argument("--grid", type=int, default=24,
                   help="value-map cells along the pitch (0: no map)")
    p.set_defaults(fn=_run)
