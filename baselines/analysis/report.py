"""Match reports: the statistics table per team plus figures, as Markdown + PNG + JSON."""

from __future__ import annotations

import json
import os
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from baselines.analysis import events, plots
from baselines.analysis.aggregate import TeamSummary, summarise
from baselines.analysis.obso import (
    OBSO_MIN_PASS_RANGE,
    TeamModel,
    fit_models,
    models_for,
    obso_field,
)
from baselines.analysis.recording import Recording, load_recording
from baselines.analysis.registry import STATISTICS


@dataclass(frozen=True)
class Moment:
    """A game moment to draw the OBSO fields for."""

    rec: Recording
    step: int
    team: int
    receiver: int
    reception: np.ndarray | None
    description: str


def select_moment(recs: Sequence[Recording]) -> Moment:
    """The longest pass over all recordings; without passes, the middle of the first
    recording with the team in possession attacking towards its off-ball player."""
    best: tuple[float, Moment] | None = None
    for rec in recs:
        for tr in events.passes(rec):
            if best is None or tr.range > best[0]:
                pos = rec.player_pos[tr.second.start, tr.second.player, :2]
                what = (f"at the longest pass ({tr.range:.1f} m, {rec.agents[tr.first.player]} "
                        f"to {rec.agents[tr.second.player]}, t = {rec.time[tr.first.end]:.1f} s)")
                best = (tr.range, Moment(rec, tr.first.end, tr.first.team, tr.second.player,
                                         pos, what))
    if best is not None:
        return best[1]
    rec = recs[0]
    step = rec.n_steps // 2
    last = int(rec.last_touch[step])
    team = int(rec.team[last]) if last >= 0 else 0
    players = rec.players(team)
    dist = np.linalg.norm(rec.player_pos[step, players, :2] - rec.ball_pos[step, :2], axis=-1)
    receiver = int(players[np.argmax(dist)])
    what = (f"at mid-match of the first recording (t = {rec.time[step]:.1f} s; there were no "
            f"passes), for {rec.agents[receiver]}, the {rec.team_label(team)} player farthest "
            "from the ball")
    return Moment(rec, step, team, receiver, None, what)


def _write_text(path: Path, text: str) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


def statistics_table(summaries: Mapping[str, TeamSummary]) -> str:
    labels = list(summaries)
    estimates = {label: s.estimates() for label, s in summaries.items()}
    lines = ["| Type | Statistic | Unit | " + " | ".join(labels) + " |",
             "|---|---|---|" + "---|" * len(labels)]
    for stat in STATISTICS:
        if not any(stat.key in e for e in estimates.values()):
            continue
        cells = []
        for label in labels:
            est = estimates[label].get(stat.key)
            cells.append("n/a" if est is None else f"{est.format()} (n={est.n})")
        lines.append(f"| {stat.group} | {stat.title} | {stat.unit} | " + " | ".join(cells) + " |")
    lines.append("| Match | Goals for / against | goals | " + " | ".join(
        f"{summaries[x].goals_for} / {summaries[x].goals_against}" for x in labels) + " |")
    return "\n".join(lines)


def models_table(models: Mapping[str, TeamModel]) -> str:
    lines = ["| Team | v_p (m/s) | v_b (m/s) | transition mean (m) | transition sd (m) | "
             "passes | transitions | touches | goals |", "|---|" + "---|" * 8]
    for label, m in models.items():
        sd = np.sqrt(np.diag(m.transition.cov))
        lines.append(f"| {label} | {m.motion.player_speed:.2f} | {m.motion.ball_speed:.2f} | "
                     f"({m.transition.mean[0]:.1f}, {m.transition.mean[1]:.1f}) | "
                     f"({sd[0]:.1f}, {sd[1]:.1f}) | {m.n_passes} | {m.n_transitions} | "
                     f"{m.n_touches} | {m.n_goals} |")
    return "\n".join(lines)


def plain(text: str) -> str:
    """Docstring markup to plain Markdown text: ``code`` and :role:`name` become name."""
    text = re.sub(r":[a-z]+:`~?([^`]+)`", r"\1", text)
    return re.sub(r"``([^`]+)``", r"\1", text)


def _definitions() -> str:
    return "\n".join(
        f"- **{s.title}** ({s.unit}): {plain(s.description.split(':', 1)[1].strip())}"
        for s in STATISTICS)


def write_report(recordings: Sequence[str | os.PathLike[str] | Recording],
                 out_dir: str | os.PathLike[str], nx: int = 48,
                 obso_min_range: float = OBSO_MIN_PASS_RANGE) -> Path:
    """Compute everything for ``recordings`` and write ``report.md``, ``statistics.json`` and
    figures into ``out_dir``; returns the Markdown path."""
    recs = [r if isinstance(r, Recording) else load_recording(r) for r in recordings]
    if not recs:
        raise ValueError("no recordings given")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    models = fit_models(recs)
    summaries = summarise(recs, models, obso_min_range)

    moment = select_moment(recs)
    field = obso_field(moment.rec, moment.step, moment.team, models_for(moment.rec, models),
                       nx=nx)
    for stale in ("obso_ecdf.png",):  # figures that may be left out: none from earlier runs
        (out / stale).unlink(missing_ok=True)
    shown, undefined = plots.plotted_statistics(summaries)
    figures: dict[str, tuple[Path | None, str]] = {
        "Trajectories (first recording)": (
            plots.plot_trajectories(recs[0], out / "trajectories.png"), ""),
        "OBSO components": (plots.plot_obso(
            moment.rec, moment.step, field, moment.receiver, out / "obso_fields.png",
            moment.reception), f"Drawn {moment.description}."),
        "Per-episode values": (
            plots.plot_distributions(summaries, out / "distributions.png"),
            "Undefined in every episode, so not drawn: " + ", ".join(s.title for s in undefined)
            + "." if undefined else ""),
    }
    if plots.has_passes(summaries):
        figures["Receiver OBSO ECDFs"] = (plots.plot_obso_ecdf(summaries, out / "obso_ecdf.png"),
                                          "")
    else:
        figures["Receiver OBSO ECDFs"] = (None, f"Not drawn: no team made a pass of "
                                          f"{obso_min_range:g} m or more in these recordings.")
    n_steps = sum(r.n_steps - 1 for r in recs)
    md = [
        "# Match report", "",
        f"{len(recs)} recording(s), {n_steps} control steps, "
        f"{sum(r.duration for r in recs):.1f} s of play. Values are means over episodes ± "
        "standard error (sample std of episode values / sqrt(n)); n counts episodes in which "
        "the statistic is defined. Division of labour aggregates as 1 - E[crowding] / "
        f"E[close to ball]. Receiver OBSO uses passes of {obso_min_range:g} m or more.", "",
        "## Behaviour statistics", "", statistics_table(summaries), "",
        "## Fitted OBSO models", "", models_table(models), "",
        "## Figures", "",
        *[f"### {title}\n\n" + (f"![{title}]({path.name})\n\n" if path else "")
          + (f"{note}\n\n" if note else "") for title, (path, note) in figures.items()],
        "## Definitions", "", _definitions(), "",
    ]
    _write_text(out / "report.md", "\n".join(md))
    data = {
        label: {key: {"mean": e.mean, "se": e.se, "n": e.n}
                for key, e in s.estimates().items()}
        | {"goals_for": s.goals_for, "goals_against": s.goals_against,
           "episodes": s.n_episodes}
        for label, s in summaries.items()
    }
    _write_text(out / "statistics.json", json.dumps(data, indent=2, allow_nan=True))
    return out / "report.md"
