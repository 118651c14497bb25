"""Elo update against hand-computed values, anchoring and top-3 reporting."""

from __future__ import annotations

import pytest

from baselines.league.elo import EloTable, elo_update, expected_score, top_k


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
