"""Figures for match reports: fields and trajectories on an mplsoccer pitch, distributions."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from mplsoccer import Pitch  # noqa: E402

from baselines.analysis.aggregate import TeamSummary  # noqa: E402
from baselines.analysis.obso import ObsoField  # noqa: E402
from baselines.analysis.recording import Recording  # noqa: E402
from baselines.analysis.registry import STATISTICS  # noqa: E402

TEAM_COLOURS = ("tab:blue", "tab:red")


def _draw_pitch(length: float, width: float, **kwargs) -> tuple[plt.Figure, np.ndarray]:
    """Pitches with markings in proportion to the env's (small) pitch: mplsoccer's 0-100
    'opta' coordinates, displayed with the aspect ratio of ``length`` x ``width``."""
    pitch = Pitch(pitch_type="opta", line_color="black", pitch_color="white", linewidth=1,
                  goal_type="box")
    fig, axes = pitch.draw(**kwargs)
    for ax in np.atleast_1d(axes).flat:
        ax.set_aspect(width / length)
    return fig, axes


def _shift(xy: np.ndarray, length: float, width: float) -> np.ndarray:
    """Env coordinates (metres, origin at the centre) to the pitch's 0-100 coordinates."""
    return (np.asarray(xy)[..., :2] + [length / 2, width / 2]) / [length, width] * 100.0


def _save(fig: plt.Figure, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return path


def plot_trajectories(rec: Recording, path: Path, start: int = 0, stop: int | None = None
                      ) -> Path:
    """Ball (black) and player trajectories (home blue, away red; one line style per shirt)
    between two steps: hollow circles where they start, filled ones where they end; a legend
    below the pitch names them (no labels on the pitch that could overlap)."""
    length, width = map(float, rec.pitch[start, :2])
    fig, ax = _draw_pitch(length, width, figsize=(8, 6.2))
    steps = slice(start, stop)
    styles = ("-", "--", ":", "-.")
    for i in range(rec.n_players):
        team = int(rec.team[i])
        shirt = int(np.flatnonzero(rec.players(team) == i)[0])
        colour = TEAM_COLOURS[team]
        xy = _shift(rec.player_pos[steps, i], length, width)
        ax.plot(xy[:, 0], xy[:, 1], color=colour, lw=1.1, alpha=0.8,
                ls=styles[shirt % len(styles)], label=rec.agents[i])
        ax.scatter(*xy[0], s=45, facecolors="white", edgecolors=colour, zorder=3)
        ax.scatter(*xy[-1], s=45, color=colour, zorder=3)
    ball = _shift(rec.ball_pos[steps], length, width)
    ax.plot(ball[:, 0], ball[:, 1], color="black", lw=1.4, label="ball")
    ax.scatter(*ball[0], s=30, facecolors="white", edgecolors="black", zorder=4)
    ax.scatter(*ball[-1], s=30, color="black", zorder=4)
    moved = float(np.linalg.norm(np.diff(rec.ball_pos[steps, :2], axis=0), axis=1).sum())
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.01), ncol=rec.n_players + 1,
              fontsize=8, frameon=False)
    t0, t1 = rec.time[start], rec.time[steps][-1]
    ax.set_title(f"Trajectories {t0:.1f}-{t1:.1f} s: {rec.team_label(0)} (blue) attacks "
                 f"left to right, {rec.team_label(1)} (red) right to left\n"
                 f"hollow = start, filled = end; the ball travelled {moved:.1f} m", fontsize=10)
    return _save(fig, path)


def plot_obso(rec: Recording, step: int, field: ObsoField, receiver: int, path: Path,
              reception: np.ndarray | None = None) -> Path:
    """The paper's OBSO overview (Figure "obso_overview"): team pitch control, ball transition,
    score model and the receiver's OBSO at one moment, with players and ball."""
    grid = field.grid
    fig, axes = _draw_pitch(grid.length, grid.width, nrows=1, ncols=4, figsize=(20, 4.5))
    panels = [("Pitch control (attacking team)", field.team_control, "bwr_r", (0, 1)),
              ("Ball transition (1/m²)", field.transition, "Greens", None),
              ("Score model", field.score, "Oranges", None),
              (f"Receiver OBSO: {rec.agents[receiver]} (1/m²)", field.player_obso(receiver),
               "viridis", None)]
    extent = (0, 100, 0, 100)
    for ax, (title, values, cmap, lim) in zip(axes, panels, strict=True):
        vmin, vmax = lim or (0, max(float(np.max(values)), 1e-12))
        im = ax.imshow(grid.as_image(values), extent=extent, origin="lower", cmap=cmap,
                       vmin=vmin, vmax=vmax, alpha=0.85, zorder=0,
                       aspect=grid.width / grid.length)
        fig.colorbar(im, ax=ax, fraction=0.03)
        players = _shift(rec.player_pos[step], grid.length, grid.width)
        ax.scatter(players[:, 0], players[:, 1], c=[TEAM_COLOURS[k] for k in rec.team],
                   edgecolors="white", s=50, zorder=3)
        ax.scatter(*_shift(rec.ball_pos[step], grid.length, grid.width), c="black", s=20,
                   zorder=4)
        if reception is not None:
            ax.scatter(*_shift(reception, grid.length, grid.width), marker="x", c="black",
                       s=60, zorder=4)
        ax.set_title(title, fontsize=10)
    fig.suptitle(f"t = {rec.time[step]:.2f} s: total receiver OBSO {field.total(receiver):.3g}")
    return _save(fig, path)


#: Below this many episodes per team label, distributions are drawn as points, not histograms.
FEW_EPISODES = 8


def plotted_statistics(summaries: Mapping[str, TeamSummary]) -> tuple[list, list]:
    """(statistics with a finite value in some episode, statistics undefined everywhere)."""
    shown, undefined = [], []
    for stat in STATISTICS:
        values = [v for s in summaries.values() for v in s.episodes.get(stat.key, [])]
        if any(stat.key in s.episodes for s in summaries.values()):
            (shown if np.isfinite(values).any() else undefined).append(stat)
    return shown, undefined


def plot_distributions(summaries: Mapping[str, TeamSummary], path: Path) -> Path:
    """Per-episode values of every statistic defined in some episode, one colour per team
    label: points (one per episode, mean as a bar) when every label has fewer than
    ``FEW_EPISODES`` episodes, histograms otherwise."""
    stats, _ = plotted_statistics(summaries)
    few = max(s.n_episodes for s in summaries.values()) < FEW_EPISODES
    cols = 4
    rows = int(np.ceil(len(stats) / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(4 * cols, 2.7 * rows), squeeze=False)
    labels = list(summaries)
    for ax, stat in zip(axes.flat, stats, strict=False):
        for j, label in enumerate(labels):
            x = np.asarray(summaries[label].episodes.get(stat.key, []), float)
            x = x[np.isfinite(x)]
            if not x.size:
                continue
            if few:
                jitter = np.linspace(-0.12, 0.12, x.size) if x.size > 1 else np.zeros(1)
                ax.scatter(j + jitter, x, color=f"C{j}", s=25, zorder=3)
                ax.hlines(x.mean(), j - 0.25, j + 0.25, color=f"C{j}", lw=2)
            else:
                ax.hist(x, bins=10, alpha=0.5, label=label, color=f"C{j}")
        if few:
            ax.set_xticks(range(len(labels)), labels, fontsize=8)
            ax.set_xlim(-0.6, len(labels) - 0.4)
            ax.set_ylabel(stat.unit, fontsize=8)
            if stat.unit in ("proportion", "probability"):
                ax.set_ylim(-0.05, 1.05)
        else:
            ax.set_xlabel(stat.unit, fontsize=8)
            ax.set_ylabel("episodes", fontsize=8)
        ax.set_title(stat.title, fontsize=9)
    for ax in axes.flat[len(stats):]:
        ax.axis("off")
    if not few and axes.flat[0].get_legend_handles_labels()[0]:
        axes.flat[0].legend(fontsize=7)
    n = ", ".join(f"{label}: {s.n_episodes}" for label, s in summaries.items())
    kind = "one point per episode, bar = mean" if few else "histograms"
    fig.suptitle(f"Per-episode values ({kind}; episodes {n})")
    fig.tight_layout()
    return _save(fig, path)


def has_passes(summaries: Mapping[str, TeamSummary]) -> bool:
    return any(summary.passes for summary in summaries.values())


def plot_obso_ecdf(summaries: Mapping[str, TeamSummary], path: Path) -> Path:
    """Empirical CDFs of receiver OBSO and total receiver OBSO over passes (paper Figure
    "obso_results_normalized"). Raises ``ValueError`` when no team made a pass."""
    if not has_passes(summaries):
        raise ValueError("no passes in these recordings: the OBSO ECDFs have nothing to show")
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    for j, (label, summary) in enumerate(summaries.items()):
        for ax, attr in zip(axes, ("receiver_obso", "total_receiver_obso"), strict=True):
            x = np.sort([getattr(p, attr) for p in summary.passes])
            if x.size:
                ax.step(x, np.arange(1, x.size + 1) / x.size, where="post", color=f"C{j}",
                        label=f"{label} ({x.size} passes)")
    for ax, title in zip(axes, ("Receiver OBSO (1/m²)", "Total receiver OBSO"), strict=True):
        ax.set_title(title)
        ax.set_ylabel("ECDF")
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=8)
    fig.tight_layout()
    return _save(fig, path)
