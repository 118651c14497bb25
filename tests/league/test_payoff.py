"""Nash averaging against hand-solved games, and the decayed beta payoff counts."""

from __future__ import annotations

import numpy as np
import pytest

from baselines.league.payoff import (
    PAIR_DECAY,
    PayoffTable,
    game_value,
    max_entropy_nash,
    nash_averaging,
)
from benchmarks.payoff_decay import GLOBAL_DECAY, always_winner, tracking

# Win rates of rock, paper, scissors against each other (row beats column with prob. M).
RPS = np.array([[0.5, 0.0, 1.0],
                [1.0, 0.5, 0.0],
                [0.0, 1.0, 0.5]])


def test_rock_paper_scissors_has_the_uniform_nash_and_equal_fitness():
    p, f = nash_averaging(RPS)
    np.testing.assert_allclose(p, [1 / 3] * 3, atol=1e-6)
    np.testing.assert_allclose(f, [0.5] * 3, atol=1e-6)


def test_a_dominated_agent_gets_no_nash_mass_and_lower_fitness():
    # Agent 3 loses to everyone (win rate 0.2); the RPS cycle is unchanged.
    m = np.full((4, 4), 0.8)
    m[:3, :3] = RPS
    m[3, :] = 0.2
    m[3, 3] = 0.5
    p, f = nash_averaging(m)
    np.testing.assert_allclose(p, [1 / 3, 1 / 3, 1 / 3, 0.0], atol=1e-6)
    np.testing.assert_allclose(f, [0.5, 0.5, 0.5, 0.2], atol=1e-6)


def test_a_transitive_game_puts_all_mass_on_the_strongest():
    m = np.array([[0.5, 0.7, 0.9], [0.3, 0.5, 0.6], [0.1, 0.4, 0.5]])
    p, f = nash_averaging(m)
    np.testing.assert_allclose(p, [1, 0, 0], atol=1e-6)
    np.testing.assert_allclose(f, m[:, 0], atol=1e-6)


def _with_duplicate(m: np.ndarray, i: int) -> np.ndarray:
    idx = list(range(len(m))) + [i]
    return m[np.ix_(idx, idx)]


def test_a_duplicated_agent_does_not_change_anyone_elses_fitness():
    # A non-trivial game: a weighted cycle plus an agent outside the support.
    m = np.array([[0.5, 0.3, 0.8, 0.9],
                  [0.7, 0.5, 0.4, 0.7],
                  [0.2, 0.6, 0.5, 0.6],
                  [0.1, 0.3, 0.4, 0.5]])
    p, f = nash_averaging(m)
    for dup in range(4):
        p2, f2 = nash_averaging(_with_duplicate(m, dup))
        np.testing.assert_allclose(f2[:4], f, atol=1e-5)
        assert f2[4] == pytest.approx(f[dup], abs=1e-5)
        # Max entropy splits the duplicated agent's mass equally between the copies.
        assert p2[dup] == pytest.approx(p2[4], abs=1e-4)
        assert p2[dup] + p2[4] == pytest.approx(p[dup], abs=1e-4)
    assert np.all(f <= 0.5 + 1e-6) and np.allclose(f[p > 1e-6], 0.5, atol=1e-6)


def test_max_entropy_picks_the_uniform_point_of_a_degenerate_game():
    # All agents tie: every distribution is a Nash equilibrium; max entropy is uniform.
    np.testing.assert_allclose(max_entropy_nash(np.zeros((5, 5))), [0.2] * 5, atol=1e-6)
    value, _ = game_value(np.array([[0.0, 1.0], [-1.0, 0.0]]))
    assert value == pytest.approx(0.0, abs=1e-9)


def test_payoff_counts_follow_the_beta_model_with_draws_counting_for_both():
    t = PayoffTable(3, decay=1.0)
    np.testing.assert_allclose(t.payoff(), 0.5)
    t.record(0, 1, +1)
    t.record(0, 1, +1)
    t.record(0, 1, 0)
    # wins 3 (2 + draw), losses 1 (draw): B(1 + 3, 1 + 1) has mean 4/6.
    assert t.payoff()[0, 1] == pytest.approx(4 / 6)
    assert t.payoff()[1, 0] == pytest.approx(2 / 6)
    np.testing.assert_allclose(t.payoff() + t.payoff().T, 1.0)
    t.record(2, 2, +1)  # self-play stays at one half
    assert t.payoff()[2, 2] == pytest.approx(0.5)


def test_payoff_counts_decay_exponentially():
    t = PayoffTable(2, decay=0.5)
    t.record(0, 1, +1)
    t.record(0, 1, -1)  # the older win now counts 0.5
    assert t.wins[0, 1] == pytest.approx(0.5) and t.losses[0, 1] == pytest.approx(1.0)
    for _ in range(30):
        t.record(0, 1, -1)
    assert t.wins[0, 1] < 1e-8
    assert t.payoff()[0, 1] == pytest.approx(1 / (1 + 1 + 2), rel=1e-3)  # losses -> 2


def test_reset_agent_and_state_round_trip():
    t = PayoffTable(3, decay=0.9)
    t.record(0, 1, +1)
    t.record(2, 1, -1)
    t2 = PayoffTable.from_state_dict(t.state_dict())
    np.testing.assert_allclose(t2.payoff(), t.payoff())
    t2.reset_agent(1)
    np.testing.assert_allclose(t2.payoff()[1], 0.5)
    np.testing.assert_allclose(t2.payoff()[:, 1], 0.5)
    with pytest.raises(ValueError, match=r"\+1, 0 or -1"):
        t.record(0, 1, 2)


def test_only_the_pair_that_plays_forgets():
    t = PayoffTable(4, decay=0.5)
    t.record(2, 3, +1)
    for _ in range(5):
        t.record(0, 1, 0)  # other pairs' matches leave (2, 3) alone
    assert t.wins[2, 3] == pytest.approx(1.0) and t.losses[3, 2] == pytest.approx(1.0)
    assert t.evidence()[0, 1] == pytest.approx(2 * (1 + 0.5 + 0.25 + 0.125 + 0.0625))
    with pytest.raises(ValueError, match=r"agents must lie in \[0, 4\)"):
        t.record(0, 4, 1)


def test_pair_decay_keeps_a_decisive_winner_visible_at_population_16():
    """benchmarks/payoff_decay.py: after 4000 matches among 16 agents an agent that beats
    everyone had a mean payoff of 0.63 under the old rule (every count decayed by 0.99 at
    every match: under one effective match per pair) and 0.94 with PAIR_DECAY (16 matches
    per pair), its Nash-fitness lead over the others 0.13 against 0.44."""
    old = always_winner(16, "global", GLOBAL_DECAY, 4000, seed=0)
    new = always_winner(16, "pair", PAIR_DECAY, 4000, seed=0)
    assert old["winner_payoff"] < 0.7 and old["evidence"] < 1.5
    assert new["winner_payoff"] > 0.92 and 12 < new["evidence"] < 20
    assert new["nash_gap"] > 0.4 > 0.2 > old["nash_gap"]


def test_pair_decay_tracks_a_strength_change_within_tens_of_pair_matches():
    """Population 4, 500 matches of losing, then winning: the mean payoff passes 0.5 after
    about 13 matches of a pair (1 / (1 - 0.95) = 20 effective matches are remembered)."""
    row = tracking(4, "pair", PAIR_DECAY, 500, seed=0)
    assert 8 <= row["tracking_pair"] <= 20
    slow = tracking(4, "pair", 0.99, 500, seed=0)
    assert slow["tracking_pair"] > 2 * row["tracking_pair"]
