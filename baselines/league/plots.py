"""PNG plots of a league run: the payoff heatmap and Elo curves (matplotlib, Agg)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from baselines.common.files import atomic_path


def _pyplot():
    from baselines.common.extras import require

    matplotlib = require("matplotlib", "to plot league results")
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path: str | Path) -> None:
    """Writes ``fig`` to ``path`` atomically (a reader never sees half a PNG) and closes it."""
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=100)
    _pyplot().close(fig)


def plot_payoff(payoff: np.ndarray, names: Sequence[str], path: str | Path,
                title: str = "Payoff (win rate of row vs column)") -> None:
    plt = _pyplot()
    n = len(names)
    fig, ax = plt.subplots(figsize=(1.0 + 0.6 * n, 0.8 + 0.6 * n))
    im = ax.imshow(payoff, vmin=0.0, vmax=1.0, cmap="RdBu_r")
    ax.set_xticks(range(n), names, rotation=45, ha="right")
    ax.set_yticks(range(n), names)
    for i in range(n):
        for j in range(n):
            ax.text(j, i, f"{payoff[i, j]:.2f}", ha="center", va="center", fontsize=7)
    fig.colorbar(im, ax=ax)
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    _save(fig, path)


def plot_elo(rows: Sequence[Mapping[str, object]], path: str | Path) -> None:
    """Elo over env steps per player (``rows`` of ``elo.csv``); evaluators dashed."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7, 4))
    players = sorted({str(r["player"]) for r in rows})
    for name in players:
        pts = [(float(r["env_steps"]), float(r["elo"])) for r in rows if r["player"] == name]
        kind = next(str(r["kind"]) for r in rows if r["player"] == name)
        xs, ys = zip(*pts)
        ax.plot(xs, ys, "--" if kind == "evaluator" else "-o", label=name, markersize=3)
    top = sorted({float(r["env_steps"]) for r in rows})
    best = [max((float(r["elo"]) for r in rows if float(r["env_steps"]) == s
                 and r["kind"] == "agent"), default=np.nan) for s in top]
    ax.plot(top, best, "k-", linewidth=2.5, alpha=0.4, label="top agent")
    ax.set_xlabel("environment steps")
    ax.set_ylabel("Elo (random = 1000)")
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    _save(fig, path)


def plot_rated_snapshots(points: Sequence[Mapping[str, float]], lines: Mapping[str, float],
                         path: str | Path) -> None:
    """Elo of frozen agents over env steps (``points``: ``env_steps``, ``elo``, ``low``,
    ``high``) with their intervals; other players' ratings (``lines``) as horizontal lines."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7, 4))
    ys = np.array([p["elo"] for p in points])
    err = np.array([[p["elo"] - p["low"], p["high"] - p["elo"]] for p in points]).T
    ax.errorbar([p["env_steps"] for p in points], ys, yerr=err, fmt="-o", color="k",
                capsize=3, label="top agent (frozen)")
    for k, (name, rating) in enumerate(sorted(lines.items(), key=lambda x: x[1])):
        ax.axhline(rating, linestyle="--", color=f"C{k}", label=f"{name} ({rating:.0f})")
    ax.set_xlabel("environment steps")
    ax.set_ylabel("Elo (random = 1000)")
    ax.legend(fontsize=7)
    fig.tight_layout()
    _save(fig, path)
