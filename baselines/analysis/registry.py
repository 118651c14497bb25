"""The list of behaviour statistics reported for a team, and their evaluation on an episode."""

from __future__ import annotations

import inspect
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np

from baselines.analysis import obso
from baselines.analysis import statistics as st
from baselines.analysis.recording import Recording


@dataclass(frozen=True)
class Statistic:
    """A named per-episode statistic; ``ratio_of=(a, b)`` aggregates as 1 - E[a] / E[b]."""

    key: str
    group: str
    fn: Callable[..., np.ndarray]
    unit: str = "proportion"
    needs_models: bool = False
    ratio_of: tuple[str, str] | None = None

    @property
    def title(self) -> str:
        return self.description.split(":", 1)[0]

    @property
    def description(self) -> str:
        doc = inspect.getdoc(self.fn) or self.key
        return " ".join(doc.split("\n\n", 1)[0].split())


STATISTICS: tuple[Statistic, ...] = (
    Statistic("speed", "Basic", st.speed, "m/s"),
    Statistic("getting_up", "Basic", st.getting_up),
    Statistic("upright", "Basic", st.upright),
    Statistic("ball_control", "Football", st.ball_control),
    Statistic("possession", "Football", st.possession),
    Statistic("ball_to_goal_velocity", "Football", st.ball_to_goal_velocity, "m/s"),
    Statistic("pass_frequency", "Football", st.pass_frequency),
    Statistic("pass_range", "Football", st.pass_range),
    Statistic("passes_10m", "Football", st.passes_10m, "per 90 s"),
    Statistic("close_to_ball", "Football", st.close_to_ball),
    Statistic("net_interceptions", "Football", st.net_interceptions, "per 90 s"),
    Statistic("interceptions_by_opponent", "Football", st.interceptions_by_opponent,
              "per 90 s"),
    Statistic("division_of_labour", "Team work", st.division_of_labour,
              ratio_of=("ball_crowding", "close_to_ball")),
    Statistic("territory", "Team work", st.territory),
    Statistic("ball_crowding", "Team work", st.ball_crowding),
    Statistic("teammates_spread_out", "Team work", st.teammates_spread_out),
    Statistic("receiver_obso", "Team work", obso.receiver_obso, "1/m^2", needs_models=True),
    Statistic("total_receiver_obso", "Team work", obso.total_receiver_obso, "probability",
              needs_models=True),
)


def by_key(key: str) -> Statistic:
    return next(s for s in STATISTICS if s.key == key)


def episode_statistics(rec: Recording, models: Mapping[str, obso.TeamModel] | None = None,
                       obso_min_range: float = obso.OBSO_MIN_PASS_RANGE,
                       ) -> tuple[dict[str, np.ndarray], list[obso.PassObso]]:
    """All statistics of one episode, ``key -> (2,)`` (home, away), plus the per-pass OBSO
    values (passes of at least ``obso_min_range`` m: 15 in the paper's main table, 5 in its
    appendix ECDFs). OBSO statistics are skipped when ``models`` is None."""
    values: dict[str, np.ndarray] = {}
    passes: list[obso.PassObso] = []
    if models is not None:
        passes = obso.pass_obso(rec, obso.models_for(rec, models), obso_min_range)
    for stat in STATISTICS:
        if stat.needs_models:
            if models is not None:
                values[stat.key] = stat.fn(rec, models, values=passes)
        else:
            values[stat.key] = np.asarray(stat.fn(rec), float)
    return values, passes
