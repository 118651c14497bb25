"""Nash averaging against hand-solved games, and the decayed beta payoff counts."""

from __future__ import annotations

import numpy as np
import pytest

from baselines.league.payoff import PayoffTable, game_value, max_entropy_nash, nash_averaging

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
