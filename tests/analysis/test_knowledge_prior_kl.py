"""Prior-KL event-triggered averages around kicks, with priors whose KL is known."""

from __future__ import annotations

import json

import numpy as np
import pytest

import football_env
from baselines.analysis.agent import HistoryPolicy
from baselines.analysis.knowledge import build_dataset
from baselines.analysis.prior_kl import event_triggered, event_triggered_kl, kicks, write_prior_kl
from baselines.analysis.rollout import play


def _chaser(observation) -> np.ndarray:
    """BoxHead (roll, steer, kick): turn to the ball, roll at it, kick within 1 m."""
    ball = np.asarray(observation["ball_ego_position"], float).ravel()
    angle = np.arctan2(ball[1], ball[0])
    roll = -1.0 if abs(angle) < 0.6 else -0.2  # negative roll drives the BoxHead forwards
    kick = 1.0 if np.hypot(ball[0], ball[1]) < 1.0 else -1.0
    return np.array([roll, -np.clip(angle, -1.0, 1.0), kick], np.float32)


def test_event_triggered_windows_are_centred_and_padded_with_nan():
    w = event_triggered(np.arange(10.0), np.array([1, 8]), 2)
    np.testing.assert_array_equal(w[0], [np.nan, 0, 1, 2, 3])
    np.testing.assert_array_equal(w[1], [6, 7, 8, 9, np.nan])


@pytest.fixture(scope="module")
def games():
    env = football_env.parallel_env(walker="boxhead", team_size=1, time_limit=4.0)

    def chase(history):
        o = history[-1]
        rows = [{k: v[i] for k, v in o.items()} for i in range(len(o["ball_ego_position"]))]
        mean = np.stack([_chaser(r) for r in rows]).astype(float)
        return mean, np.full(mean.shape, 0.05), np.tile([1.0, -1.0], (len(rows), 1))

    def still(history):
        b = len(history[-1]["ball_ego_position"])
        return np.zeros((b, 3)), np.ones((b, 3))

    agent = HistoryPolicy(chase, channels=("scoring", "conceding"))
    priors = {"same": HistoryPolicy(chase), "still": HistoryPolicy(still)}
    # seed 1: the chaser reaches and kicks the ball within the 4 s
    return play(env, agent, 1, seed=1, opponents={"away_0": _chaser}, priors=priors,
                show_progress=False)


def test_kl_to_an_identical_prior_is_zero_and_to_another_is_positive_around_kicks(games):
    assert len(kicks(games[0], 0)) >= 1
    windows, means, n = event_triggered_kl(games, 5)
    assert n >= 1 and windows["same"].shape == (n, 11)
    assert np.nanmax(windows["same"]) == 0.0 and means["same"] == 0.0
    assert np.nanmin(windows["still"]) > 0.0


def test_prior_kl_report_and_the_value_timeline(games, tmp_path):
    write_prior_kl(games, tmp_path, window_s=0.3, meta={"agent": "chaser"})
    data = json.loads((tmp_path / "prior_kl.json").read_text())
    assert data["kicks"] >= 1 and data["priors"]["same"]["at_kick"] == 0.0
    assert (tmp_path / "prior_kl_play.png").stat().st_size > 1000
    assert "| still |" in (tmp_path / "prior_kl.md").read_text()


def test_knowledge_probes_refuse_an_agent_without_internal_state(games):
    with pytest.raises(ValueError, match="internal state"):
        build_dataset(games)
