"""Evaluation series (baselines.league.evaluation) and their command (benchmarks/evaluate.py)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from baselines.league.evaluation import (
    STILL_SECONDS,
    MatchRecord,
    StallMeter,
    evaluate,
    summarise,
    t_interval,
)
from benchmarks import evaluate as evaluate_cli


class _StillEnv:
    """Stands in for an env: match states with given speeds (player 0, ball)."""

    def __init__(self) -> None:
        self.player, self.ball, self.time = 0.0, 0.0, 0.0

    def match_state(self) -> dict:
        return {"ball_vel": np.array([self.ball, 0.0, 0.0]),
                "player_vel": np.array([[self.player, 0.0, 0.0]]), "time": self.time}


def _feed(meter: StallMeter, env: _StillEnv, speeds: list[tuple[float, float]]) -> None:
    info = {"goal_team": -1, "physics_unstable": False}
    for player, ball in speeds:
        env.player, env.ball = player, ball
        meter({}, {}, {}, {}, {"home_0": info})


def test_a_stall_is_player_and_ball_still_for_at_least_a_second():
    env = _StillEnv()
    meter = StallMeter(env, [0])
    steps = int(round(STILL_SECONDS / 0.03))
    # 2 s both still (a stall), 0.5 s both still (a pause), 1.5 s the ball rolling
    _feed(meter, env, [(0.0, 0.0)] * (2 * steps) + [(3.0, 0.0)] + [(0.0, 0.0)] * (steps // 2)
          + [(0.0, 2.0)] * (steps + steps // 2))
    share, longest, ball_still = meter.stalls(0.03)
    total = 2 * steps + 1 + steps // 2 + steps + steps // 2
    assert share == pytest.approx(2 * steps / total)
    assert longest == pytest.approx(2 * steps * 0.03)
    assert ball_still == pytest.approx((2 * steps + 1 + steps // 2) * 0.03)


def test_summary_intervals_and_results_from_the_players_side():
    records = [MatchRecord(k, k % 2 == 0, gf, ga, 90.0, s, 0.0, 0.0, None if gf + ga == 0
                           else 10.0, False) for k, (gf, ga, s) in
               enumerate([(2, 0, 0.1), (1, 1, 0.2), (0, 1, 0.0), (0, 0, 0.5)])]
    s = summarise(records)
    assert (s["wins"], s["draws"], s["losses"]) == (1, 2, 1)
    assert (s["goals_for"], s["goals_against"], s["goalless"]) == (3, 2, 1)
    # mean 0.25, s.d. 1.258, t(0.975, 3) = 3.182: half-width 2.0
    assert (s["goal_diff"], s["ci95_low"], s["ci95_high"]) == t_interval([2, 0, -1, 0])
    assert s["goal_diff"] == 0.25
    assert (s["ci95_low"], s["ci95_high"]) == pytest.approx((-1.752, 2.252), abs=1e-3)
    assert s["stall_share"] == pytest.approx(0.2) and s["stall_ci95_low"] == 0.0  # clipped
    assert s["first_goal_median_s"] == 10.0
    with pytest.raises(ValueError, match="no matches"):
        summarise([])


def test_series_alternate_sides_and_do_not_depend_on_the_number_of_processes():
    one = evaluate("chaser_shooter", "random", matches=3, seconds=1.0, first_seed=10_000)
    assert [r.home for r in one] == [True, False, True]
    assert [r.seed for r in one] == [10_000, 10_001, 10_002]
    two = evaluate("chaser_shooter", "random", matches=3, seconds=1.0, first_seed=10_000,
                   jobs=2)
    assert [(r.seed, r.goal_diff, r.stall_share, r.longest_ball_still) for r in two] == \
        [(r.seed, r.goal_diff, r.stall_share, r.longest_ball_still) for r in one]
    with pytest.raises(ValueError, match="matches must be at least 1"):
        evaluate("random", "random", matches=0)


def test_the_command_writes_its_report_and_rejects_unknown_players(tmp_path, capsys):
    out = tmp_path / "eval.json"
    report = evaluate_cli.main(["chaser", "--opponents", "defender", "--matches", "2",
                                "--seconds", "1.5", "--out", str(out)])
    assert json.loads(out.read_text()) == json.loads(json.dumps(report))
    series = report["series"]["defender"]
    assert series["summary"]["matches"] == 2 and len(series["matches"]) == 2
    assert "| defender | 2 |" in capsys.readouterr().out
    with pytest.raises(SystemExit):
        evaluate_cli.main(["kicker", "--opponents", "random", "--matches", "1"])
    assert "unknown policy 'kicker'" in capsys.readouterr().err
