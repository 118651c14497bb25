"""Episode aggregation and standard errors (Appendix "Collecting Behavioral Statistics")."""

import numpy as np
import pytest

from baselines.analysis.aggregate import mean_se, one_minus_ratio, summarise
from baselines.analysis.registry import STATISTICS
from tests.analysis.staging import Stage


def test_mean_se_is_std_of_episode_means_over_sqrt_n() -> None:
    x = [0.2, 0.4, 0.9, np.nan]
    est = mean_se(x)
    assert est.n == 3 and est.mean == pytest.approx(0.5)
    assert est.se == pytest.approx(np.std([0.2, 0.4, 0.9], ddof=1) / np.sqrt(3))
    assert np.isnan(mean_se([1.0]).se)


def test_dol_is_ratio_of_expectations() -> None:
    est = one_minus_ratio([0.1, 0.3], [0.5, 0.5])
    assert est.mean == pytest.approx(1 - 0.2 / 0.5)


def test_summarise_groups_by_team_label() -> None:
    recs = []
    for k in range(3):
        stage = Stage(101, teams={"home": "a", "away": "b"} if k < 2 else
                      {"home": "b", "away": "a"})
        stage.player_vel[:, :2, 0] = 1.0 + k  # home runs at 1, 2, 3 m/s
        recs.append(stage.build())
    summaries = summarise(recs)
    assert set(summaries) == {"a", "b"}
    speeds = summaries["a"].episodes["speed"]
    assert speeds == [1.0, 2.0, 0.0]  # "a" played away in the third match
    est = summaries["a"].estimates()
    assert est["speed"].mean == pytest.approx(1.0) and est["speed"].n == 3
    assert "receiver_obso" not in est  # no models given
    assert {s.key for s in STATISTICS if not s.needs_models} <= set(est)


def test_statistic_descriptions_come_from_docstrings() -> None:
    by = {s.key: s for s in STATISTICS}
    assert by["pass_range"].title == "Pass range"
    assert "10m" in by["pass_range"].description
