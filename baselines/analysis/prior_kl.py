"""Alignment with the drill priors around kicks, and the value decomposition over a play
(paper Section 6.2 "Transfer of behaviour via teachers and skills", Figure 11).

The football policy plays; every prior is stepped on the same observations along the
trajectory (its own recurrent state), and ``KL(pi(.|h_t) || mu_i(.|h_t))`` is measured per
step. Event-triggered averages align these KL traces on the analysed players' kicks (the
first contact step of each of their touches; the paper uses left-foot kicks, which the env
does not distinguish) over all games. The play timeline shows one player's KL to each prior
and its critic's per-channel contributions ``alpha_l * Q_l(h_t, a ~ pi)`` with the kicks
marked. Without priors (a BoxHead run has none unless Stage 2 priors are given) the command
still plays and writes the value timeline, saying that no priors were given; without values
(an exported policy) it says that instead.
"""

from __future__ import annotations

import argparse
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from baselines.analysis import events
from baselines.analysis.agent import gaussian_kl
from baselines.analysis.outputs import (
    agent_line,
    figure_path,
    markdown_table,
    save_figure,
    write_analysis,
)
from baselines.analysis.rollout import Rollout
from baselines.policy import ActionDistribution, Policy

#: Drill names whose priors see ``drills.prior_observation_keys`` of their drill.
DRILL_IDS = {"follow": "HumanoidFollow-v0", "dribble": "HumanoidDribble-v0",
             "shoot": "HumanoidShoot-v0", "kick_to_target": "HumanoidKickToTarget-v0"}


class KeysPolicy:
    """A policy that sees only ``keys`` of the football observation (a drill prior)."""

    def __init__(self, policy: Policy, keys: Sequence[str]) -> None:
        self.policy, self.keys = policy, tuple(keys)

    def initial_state(self, batch_size: int = 1) -> Any:
        return self.policy.initial_state(batch_size)

    def distribution(self, observation: dict[str, np.ndarray], state: Any
                     ) -> tuple[ActionDistribution, Any]:
        return self.policy.distribution({k: observation[k] for k in self.keys}, state)


def prior_kl_traces(rollout: Rollout) -> dict[str, np.ndarray]:
    """Per prior: (T, P) KL(pi || prior) of each analysed player at each row."""
    return {name: gaussian_kl(rollout.mean, rollout.std, m, s)
            for name, (m, s) in rollout.priors.items()}


def kicks(rollout: Rollout, player: int) -> np.ndarray:
    """Rows where the analysed player ``player`` (index into ``rollout.players``) starts a
    touch of the ball."""
    who = rollout.players[player]
    return np.array([t.start for t in events.touches(rollout.recording) if t.player == who],
                    int)


def event_triggered(trace: np.ndarray, at: np.ndarray, window: int) -> np.ndarray:
    """(len(at), 2 * window + 1) windows of ``trace`` centred on ``at`` (NaN off the ends)."""
    out = np.full((len(at), 2 * window + 1), np.nan)
    for k, t in enumerate(at):
        lo, hi = t - window, t + window + 1
        src = trace[max(lo, 0):min(hi, len(trace))]
        out[k, max(0, -lo):max(0, -lo) + len(src)] = src
    return out


def event_triggered_kl(rollouts: Sequence[Rollout], window: int
                       ) -> tuple[dict[str, np.ndarray], dict[str, float], int]:
    """Per prior: the stacked kick windows of all games and players, the long-run mean KL,
    and the number of kicks."""
    windows: dict[str, list[np.ndarray]] = {}
    means: dict[str, list[np.ndarray]] = {}
    n = 0
    for ro in rollouts:
        traces = prior_kl_traces(ro)
        for p in range(len(ro.players)):
            at = kicks(ro, p)
            n += len(at)
            for name, tr in traces.items():
                windows.setdefault(name, []).append(event_triggered(tr[:, p], at, window))
                means.setdefault(name, []).append(tr[:, p])
    return ({k: np.concatenate(v) for k, v in windows.items()},
            {k: float(np.mean(np.concatenate(v))) for k, v in means.items()}, n)


def _mean_se(w: np.ndarray) -> tuple[np.ndarray, np.ndarray, float, float]:
    """Mean and standard error over kicks per window step (NaN where no kick reaches), and
    the mean before and after the kick."""
    count = np.sum(np.isfinite(w), 0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # steps no kick window reaches
        mean = np.nanmean(w, 0) if len(w) else np.full(w.shape[1], np.nan)
        sd = np.nanstd(w, 0) if len(w) else np.full(w.shape[1], np.nan)
        before = np.nanmean(mean[: len(mean) // 2])
        after = np.nanmean(mean[len(mean) // 2 + 1:])
    return mean, sd / np.sqrt(np.maximum(count, 1)), before, after


def _play_range(at: np.ndarray, length: int, pad: int) -> tuple[int, int]:
    if len(at) == 0:
        return 0, length
    return max(0, int(at[0]) - pad), min(length, int(at[-1]) + pad + 1)


def plot_prior_kl(windows: dict[str, np.ndarray], dt: float, path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.5, 3.8))
    for name, w in windows.items():
        window = (w.shape[1] - 1) // 2
        t = (np.arange(w.shape[1]) - window) * dt
        mean, se, _, _ = _mean_se(w)
        ax.plot(t, mean, label=name)
        ax.fill_between(t, mean - se, mean + se, alpha=0.25)
    ax.axvline(0.0, color="black", lw=0.8)
    ax.set_xlabel("time from kick (s)")
    ax.set_ylabel("KL(pi || prior) (nats)")
    ax.set_title("Event-triggered KL to the priors around kicks")
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=8)
    return save_figure(fig, path)


def plot_play(rollout: Rollout, player: int, weights: np.ndarray | None, path: Path,
              pad_s: float = 2.0) -> Path:
    """KL to each prior and the weighted per-channel values of one player over a play."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    dt = rollout.recording.control_timestep
    at = kicks(rollout, player)
    lo, hi = _play_range(at, rollout.recording.n_steps, int(round(pad_s / dt)))
    t = np.arange(lo, hi) * dt
    fig, axes = plt.subplots(2, 1, figsize=(9, 5.5), sharex=True)
    for name, tr in prior_kl_traces(rollout).items():
        axes[0].plot(t, tr[lo:hi, player], label=name)
    axes[0].set_ylabel("KL to prior (nats)")
    if rollout.values is not None:
        w = np.ones(len(rollout.channels)) if weights is None else weights
        for k, name in enumerate(rollout.channels):
            axes[1].plot(t, w[k] * rollout.values[lo:hi, player, k], label=name)
    for ax, missing, text in ((axes[0], not rollout.priors, "no priors given"),
                              (axes[1], rollout.values is None, "the agent has no values")):
        if missing:
            ax.text(0.5, 0.5, text, transform=ax.transAxes, ha="center", va="center")
    axes[1].set_ylabel("alpha_l * Q_l")
    axes[1].set_xlabel("time (s)")
    for ax in axes:
        for k in at[(at >= lo) & (at < hi)]:
            ax.axvline(k * dt, color="grey", lw=0.8, ls="--")
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=7, loc="upper right")
    agent = rollout.recording.agents[rollout.players[player]]
    axes[0].set_title(f"{agent}: alignment with the priors and value decomposition "
                      "(dashed: kicks)")
    return save_figure(fig, path)


def value_timeline(rollout: Rollout, player: int, weights: np.ndarray | None
                   ) -> dict[str, Any]:
    """One player's ``alpha_l * Q_l`` per channel at every row of a game, and its kicks."""
    w = np.ones(len(rollout.channels)) if weights is None else np.asarray(weights)
    values = {} if rollout.values is None else {
        name: w[k] * rollout.values[:, player, k] for k, name in enumerate(rollout.channels)}
    return {"player": rollout.recording.agents[rollout.players[player]],
            "dt": rollout.recording.control_timestep, "kicks": kicks(rollout, player),
            "weights": dict(zip(rollout.channels, w.tolist())), "values": values}


def write_prior_kl(rollouts: Sequence[Rollout], out_dir: str | Path, window_s: float = 1.0,
                   weights: np.ndarray | None = None, meta: dict[str, Any] | None = None
                   ) -> Path:
    """Event-triggered KL table and figures into ``out_dir`` (``prior_kl.md`` / ``.json``,
    ``prior_kl_events.png`` when priors were given, ``prior_kl_play.png``: the KL to the
    priors and the per-channel value timeline of the player with the most kicks)."""
    if not rollouts:
        raise ValueError("no rollouts to analyse")
    meta = dict(meta or {})
    dt = rollouts[0].recording.control_timestep
    window = int(round(window_s / dt))
    windows, means, n_kicks = event_triggered_kl(rollouts, window)
    rows, data = [], {}
    for name, w in windows.items():
        mean, _, before, after = _mean_se(w)
        before, after = (float(before), float(after)) if n_kicks else (np.nan, np.nan)
        at = float(mean[window]) if n_kicks else float("nan")
        rows.append([name, f"{means[name]:.3g}", f"{before:.3g}", f"{at:.3g}", f"{after:.3g}"])
        data[name] = {"mean": means[name], "before": before, "at_kick": at, "after": after,
                      "event_triggered_mean": mean}
    best = max(((ro, p, len(kicks(ro, p))) for ro in rollouts for p in range(len(ro.players))),
               key=lambda item: item[2])
    timeline = value_timeline(best[0], best[1], weights)
    figures = {}
    if windows:
        figures["Event-triggered KL around kicks"] = plot_prior_kl(
            windows, dt, figure_path(out_dir, "prior_kl_events"))
    figures["One play: KL to the priors and value decomposition"] = plot_play(
        best[0], best[1], weights, figure_path(out_dir, "prior_kl_play"))
    md = ["# Alignment with the drill priors", "", *agent_line(meta),
          f"{len(rollouts)} game(s), {n_kicks} kicks of the analysed players; KL(pi || prior) "
          f"in nats; windows of ±{window_s:g} s around each kick.", ""]
    if rows:
        md += [markdown_table(["Prior", "mean over play", "before kick", "at kick",
                               "after kick"], rows), ""]
    else:
        md += ["No priors were given (`--prior NAME=AGENT`; a BoxHead run has none unless "
               "Stage 2 priors are given), so there is no KL to report: the play figure "
               "shows the per-channel value timeline only.", ""]
    values = {name: float(np.mean(v)) for name, v in timeline["values"].items()}
    if values:
        md += [f"Value timeline of {timeline['player']} (`alpha_l * Q_l`, mean over the "
               "game):", "", markdown_table(["Channel", "alpha_l", "mean alpha_l * Q_l"], [
                   [n, f"{timeline['weights'][n]:.3g}", f"{v:.4g}"] for n, v in values.items()]),
               ""]
    else:
        md += ["The agent has no per-channel values (its file carries no critic): no value "
               "timeline; analyse an agent file with its critic (`--agent RUN_DIR`).", ""]
    md += [f"![{title}]({path.name})\n" for title, path in figures.items()]
    return write_analysis(out_dir, "prior_kl", "\n".join(md),
                          {**meta, "kicks": n_kicks, "window_steps": window, "dt": dt,
                           "priors": data, "value_means": values,
                           "value_timeline": timeline})


def _open_prior(spec: str, env: Any) -> tuple[str, Policy]:
    from gymnasium import spaces

    from baselines.analysis.loading import load_agent

    name, sep, path = spec.partition("=")
    if not sep or not name or not path:
        raise ValueError(f"--prior expects NAME=AGENT, got {spec!r}")
    space = env.observation_space(env.possible_agents[0])
    act = env.action_space(env.possible_agents[0])
    humanoid = env.config.get("walker", "humanoid") == "humanoid"
    if name in DRILL_IDS and humanoid and not path.startswith("init"):
        from drills import prior_observation_keys

        keys = prior_observation_keys(DRILL_IDS[name])
        missing = [k for k in keys if k not in space.spaces]
        if missing:
            raise ValueError(f"prior {name!r} observes {missing}, which football lacks")
        sub = spaces.Dict({k: space[k] for k in keys})
        return name, KeysPolicy(load_agent(path, sub, act), keys)
    return name, load_agent(path, space, act)


def _run(args: argparse.Namespace) -> None:
    import sys

    from baselines.analysis.rollout import agent_meta, make_env, open_agent, opponent_policies, play

    env = make_env(args)
    agent = open_agent(args.agent, env)
    priors = dict(_open_prior(spec, env) for spec in args.prior)
    if not priors:
        print("prior-kl: no priors given (--prior NAME=AGENT); writing the per-channel value "
              "timeline only", file=sys.stderr)
    opponents = opponent_policies(args.opponent, env, args.seed)
    rollouts = play(env, agent, args.games, args.seed, opponents, priors=priors)
    weights = getattr(agent, "channel_weights", None)
    print(write_prior_kl(rollouts, args.out, args.window, weights,
                         {**agent_meta(args), "priors_given": args.prior,
                          "games": args.games}))


def register(subparsers: Any) -> None:
    """Adds the ``prior-kl`` command."""
    from baselines.analysis.rollout import add_common_arguments

    p = subparsers.add_parser("prior-kl", help="KL to the drill priors around kicks, and the "
                                               "per-channel values over a play")
    add_common_arguments(p)
    p.add_argument("--prior", action="append", default=[],
                   help="NAME=AGENT (repeat; none: only the value timeline is written); for "
                        "the humanoid, NAME follow, dribble, shoot or kick_to_target restricts "
                        "a loaded prior to its drill's prior observations")
    p.add_argument("--games", type=int, default=4)
    p.add_argument("--opponent", default="self",
                   help="self (default), random, a BoxHead bot or an exported policy file")
    p.add_argument("--window", type=float, default=1.0, help="seconds either side of a kick")
    p.set_defaults(fn=_run)
