"""Elo update against hand-computed values, anchoring and top-3 reporting."""

from __future__ import annotations

import math

import pytest

from baselines.league.elo import EloTable, elo_update, expected_score, fit_elo, top_k


def test_expected_score_and_update_match_the_textbook_formula():
    assert expected_score(1000, 1000) == 0.5
    assert expected_score(1400, 1000) == pytest.approx(10 / 11)
    ra, rb = elo_update(1000, 1000, +1, k=16)
    assert (ra, rb) == (1008.0, 992.0)
    ra, rb = elo_update(1400, 1000, 0, k=32)  # a draw costs the favourite
    assert ra == pytest.approx(1400 + 32 * (0.5 - 10 / 11))
    assert ra + rb == pytest.approx(2400)


def test_anchored_players_keep_their_rating_and_winners_rise():
    table = EloTable(k=16, anchors=["random"])
    for _ in range(20):
        table.record("agent", "random", +1)
    assert table.rating("random") == 1000.0
    assert table.rating("agent") > 1100
    table.record("agent", "chaser", -1)
    assert table.rating("chaser") > 1000
    restored = EloTable.from_state_dict(table.state_dict())
    assert restored.ratings == table.ratings and restored.anchors == {"random"}


def test_top_k_orders_by_rating():
    ratings = {"a": 1000.0, "b": 1200.0, "c": 900.0, "d": 1100.0, "random": 5000.0}
    assert top_k(ratings, ["a", "b", "c", "d"]) == [("b", 1200.0), ("d", 1100.0), ("a", 1000.0)]


def test_fit_elo_recovers_hand_solved_ratings():
    # 3 wins, 1 loss: E = 0.75 -> a is 400 log10(3) above the anchor; draws count half.
    fit = fit_elo([("a", "random", 3, 0, 1)], prior_sd=None)
    assert fit["random"] == 1000.0
    assert fit["a"] == pytest.approx(1000 + 400 * math.log10(3), abs=0.5)
    fit = fit_elo([("a", "random", 2, 2, 0)], prior_sd=None)
    assert fit["a"] == pytest.approx(1000 + 400 * math.log10(3), abs=0.5)
    # A chain: b is 3:1 over random, a is 3:1 over b -> differences add up.
    fit = fit_elo([("b", "random", 30, 0, 10), ("a", "b", 30, 0, 10)], prior_sd=None)
    assert fit["a"] - fit["b"] == pytest.approx(fit["b"] - 1000, abs=0.5)
    # The order of the series does not matter (unlike online updates).
    rows = [("a", "random", 5, 3, 2), ("a", "chaser", 1, 6, 3), ("chaser", "random", 4, 4, 2)]
    assert fit_elo(rows) == pytest.approx(fit_elo(rows[::-1]))


def test_fit_elo_prior_keeps_unbeaten_players_finite_and_refuses_bad_counts():
    fit = fit_elo([("a", "random", 8, 0, 0)])
    assert 1000 < fit["a"] < 2000
    assert fit_elo([("a", "random", 8, 0, 0)], prior_sd=100)["a"] < fit["a"]
    with pytest.raises(ValueError, match="non-negative"):
        fit_elo([("a", "random", -1, 0, 0)])
    with pytest.raises(ValueError, match="at least one"):
        fit_elo([])


def test_rated_snapshots_plot_to_a_png(tmp_path):
    from baselines.league.plots import plot_rated_snapshots

    points = [{"env_steps": s, "elo": e, "low": e - 30, "high": e + 30}
              for s, e in ((0, 1000.0), (1000, 1080.0))]
    plot_rated_snapshots(points, {"random": 1000.0, "chaser": 990.0}, tmp_path / "curve.png")
    assert (tmp_path / "curve.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
