"""Game features and decision-tree labels on a staged match with known answers."""

from __future__ import annotations

import numpy as np

from baselines.analysis.features import (
    FEATURE_NAMES,
    LABELS,
    decision_tree_labels,
    future,
    game_features,
)
from tests.analysis.staging import Stage

H0, H1, A0, A1 = range(4)


def _staged():
    s = Stage(60)  # pitch 40 x 30; home_0 (-15,-10), home_1 (-15,10), away (15, +-10)
    s.kick(H0, 5, to=(12.0, 0.0), arrive=15)  # 12 m pass to home_1 ...
    s.receive(H1, 15)
    s.kick(H1, 20, to=(14.0, 0.0), arrive=25)  # ... who touches again: a dribble
    s.receive(A0, 30)  # away_0 intercepts ...
    s.kick(A0, 35, to=(-19.5, 0.0), arrive=45)  # ... and scores in home's goal
    s.goal[46] = -1
    s.fallen[50:, H1] = True
    return s.build()


def test_all_39_table_features_are_computed_for_every_state_and_player():
    rec = _staged()
    f = game_features(rec)
    assert tuple(f) == FEATURE_NAMES and len(FEATURE_NAMES) == 39
    assert all(v.shape == (rec.n_steps, 4) and v.dtype == bool for v in f.values())


def test_event_features_follow_the_consequence_of_each_touch():
    f = game_features(_staged())
    assert f["passing_5m"][5, H0] and f["passing_10m"][5, H0] and not f["passing_15m"][5, H0]
    assert f["passing_5m"].sum() == 1  # only the passer, only at its touch
    assert f["dribbling"][15, H1] and f["dribbling"][30, A0] and not f["dribbling"][5, H0]
    assert f["agent_intercepting"][30, A0] and f["agent_intercepting"].sum() == 1
    assert f["opponent_intercepting"][30, H0] and f["opponent_intercepting"][30, H1]
    assert f["teammate_intercepting"][30, A1] and not f["teammate_intercepting"][30, A0]
    assert f["shooting"][35, A0] and f["shooting"].sum() == 1


def test_geometric_features_are_relative_to_the_players_own_goal():
    f = game_features(_staged())
    row = 16  # ball at home_1's feet at (12, 0): home's away half
    assert f["ball_in_away_half"][row, H0] and f["ball_in_home_half"][row, A0]
    assert f["agent_closest_to_ball"][row, H1] and not f["agent_closest_to_ball"][row, H0]
    assert f["teammate_closest_to_ball"][row, H0] and f["opponent_closest_to_ball"][row, A1]
    assert f["agent_in_home_half"][0, H0] and f["agent_in_home_half"][0, A0]
    assert f["opponent_in_away_half"][0, H0]
    row = 45  # ball at (-19.5, 0), half a metre from home's goal line
    assert f["ball_close_to_home_goal"][row, H0] and f["ball_close_to_away_goal"][row, A0]
    assert not f["ball_close_to_away_goal"][row, H0]
    assert f["agent_on_ground"][55, H1] and f["teammate_on_ground"][55, H0]
    assert f["opponent_on_ground"][55, A0] and not f["agent_on_ground"][55, H0]


def test_decision_tree_labels_are_exclusive_and_follow_the_tree_order():
    f = game_features(_staged())
    labels = decision_tree_labels(f)
    assert labels.shape == (60, 4) and labels.min() >= 0 and labels.max() < len(LABELS)
    assert LABELS[labels[55, H1]] == "agent on the ground"
    assert LABELS[labels[55, H0]] == "teammate on the ground"
    assert LABELS[labels[35, A0]] == "shooting"
    assert LABELS[labels[5, H0]] == "passing"
    assert LABELS[labels[16, H0]] == "teammate closest to ball, ball in away half"
    assert LABELS[labels[16, A0]] == "opponent closest to ball, ball in home half"


def test_future_features_shift_rows_by_the_horizon():
    f = game_features(_staged())["shooting"]
    ahead = future(f, 10)
    assert ahead.shape == (50, 4) and ahead[25, A0] and not ahead[35, A0]
    np.testing.assert_array_equal(future(f, 0), f)
