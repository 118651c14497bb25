"""Aggregating per-episode statistics per team label, with standard errors as in Appendix
"Collecting Behavioral Statistics": the mean over episodes and sigma / sqrt(n), sigma the
sample standard deviation of the n episode values."""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field

import numpy as np

from baselines.analysis import obso
from baselines.analysis.recording import Recording
from baselines.analysis.registry import STATISTICS, episode_statistics


@dataclass(frozen=True)
class Estimate:
    mean: float
    se: float
    n: int  # episodes in which the statistic was defined

    def format(self, digits: int = 3) -> str:
        """``mean ± se`` with ``digits`` significant digits (OBSO densities are ~1e-4)."""
        if not np.isfinite(self.mean):
            return "n/a"
        se = f" ± {self.se:.2g}" if np.isfinite(self.se) else ""
        return f"{self.mean:.{digits}g}{se}"


def mean_se(values: Iterable[float]) -> Estimate:
    """Mean and standard error of the mean over the finite episode values."""
    x = np.asarray(list(values), float)
    x = x[np.isfinite(x)]
    if x.size == 0:
        return Estimate(np.nan, np.nan, 0)
    se = float(np.std(x, ddof=1) / np.sqrt(x.size)) if x.size > 1 else np.nan
    return Estimate(float(x.mean()), se, int(x.size))


def one_minus_ratio(num: Iterable[float], den: Iterable[float]) -> Estimate:
    """1 - mean(num) / mean(den) with a delta-method standard error (for DOL, whose paper
    definition is a ratio of expectations rather than a mean of episode ratios)."""
    a, b = np.asarray(list(num), float), np.asarray(list(den), float)
    ok = np.isfinite(a) & np.isfinite(b)
    a, b = a[ok], b[ok]
    if a.size == 0 or b.mean() <= 0:
        return Estimate(np.nan, np.nan, int(a.size))
    r = a.mean() / b.mean()
    se = (float(np.std(a - r * b, ddof=1) / np.sqrt(a.size) / b.mean())
          if a.size > 1 else np.nan)
    return Estimate(float(1.0 - r), se, int(a.size))


@dataclass
class TeamSummary:
    """Everything reported for one team label across its episodes."""

    label: str
    episodes: dict[str, list[float]] = field(default_factory=dict)  # key -> per-episode values
    passes: list[obso.PassObso] = field(default_factory=list)
    goals_for: int = 0
    goals_against: int = 0
    n_episodes: int = 0

    def estimates(self) -> dict[str, Estimate]:
        out = {}
        for stat in STATISTICS:
            if stat.key not in self.episodes:
                continue
            if stat.ratio_of is not None:
                out[stat.key] = one_minus_ratio(*(self.episodes[k] for k in stat.ratio_of))
            else:
                out[stat.key] = mean_se(self.episodes[stat.key])
        return out


def summarise(recordings: Iterable[Recording],
              models: Mapping[str, obso.TeamModel] | None = None,
              obso_min_range: float = obso.OBSO_MIN_PASS_RANGE) -> dict[str, TeamSummary]:
    """Per-team-label summaries of all statistics over ``recordings``."""
    summaries: dict[str, TeamSummary] = {}
    for rec in recordings:
        values, passes = episode_statistics(rec, models, obso_min_range)
        goals = np.asarray(rec.goal)
        for team in range(2):
            label = rec.team_label(team)
            s = summaries.setdefault(label, TeamSummary(label))
            s.n_episodes += 1
            for key, v in values.items():
                s.episodes.setdefault(key, []).append(float(v[team]))
            s.passes.extend(p for p in passes if p.transition.first.team == team)
            scored = int(np.sum(goals == (1 if team == 0 else -1)))
            s.goals_for += scored
            s.goals_against += int(np.sum(goals != 0)) - scored
    return summaries
