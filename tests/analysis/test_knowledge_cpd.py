"""Counterfactual policy divergence, placement and the pass-value correlation on policies
whose answer is known (BoxHead, first step of the game only)."""

from __future__ import annotations

import numpy as np
import pytest

import football_env
from baselines.analysis.agent import HistoryPolicy
from baselines.analysis.cpd import counterfactual_policy_divergence
from baselines.analysis.pass_value import pass_value_correlation, value_map
from baselines.analysis.placement import reset_placed


@pytest.fixture(scope="module")
def env():
    e = football_env.parallel_env(walker="boxhead", team_size=2, time_limit=1.0)
    yield e
    e.close()


@pytest.fixture(scope="module")
def probe_env():
    e = football_env.parallel_env(scenario="probe", walker="boxhead")
    yield e
    e.close()


def _reads(key: str, row: int | None = None):
    """A policy whose mean is a function of one observation entry only."""
    def fn(history):
        x = np.asarray(history[-1][key], float)
        x = x[:, row] if row is not None else x
        x = x.reshape(len(x), -1)[:, :3]
        return np.tanh(x / 5.0), np.full(x.shape, 0.3)
    return HistoryPolicy(fn)


def test_reset_placed_moves_only_what_it_is_asked_to(env):
    env.reset(seed=3)
    base = env.match_state()
    obs = reset_placed(env, 3, ball_pos=(4.0, -2.0, base["ball_pos"][2]))
    state = env.match_state()
    np.testing.assert_allclose(state["ball_pos"][:2], (4.0, -2.0), atol=1e-6)
    np.testing.assert_allclose(state["player_pos"], base["player_pos"], atol=1e-6)
    assert set(obs) == set(env.possible_agents)
    pos = base["player_pos"][:, :2].copy()
    pos[2] = (-3.0, 5.0)
    reset_placed(env, 3, player_pos=pos)
    np.testing.assert_allclose(env.match_state()["player_pos"][:, :2], pos, atol=1e-6)
    np.testing.assert_allclose(env.match_state()["player_quat"], base["player_quat"], atol=1e-6)


def test_a_policy_that_reads_only_the_ball_has_zero_cpd_for_every_player(env):
    result = counterfactual_policy_divergence(env, _reads("ball_ego_position"), states=3,
                                              replacements=2, show_progress=False)
    s = result.summary()
    assert result.entities == ("ball", "home_1", "away_0", "away_1")
    assert s["ball"]["mean"] > 1e-3
    for name in ("home_1", "away_0", "away_1"):
        assert s[name]["mean"] < 1e-9


def test_a_policy_that_reads_the_teammate_is_moved_by_the_teammate_only(env):
    result = counterfactual_policy_divergence(env, _reads("teammates", 0), states=3,
                                              replacements=2, show_progress=False)
    s = result.summary()
    assert s["home_1"]["mean"] > 1e-3 and s["all_teammates"]["mean"] == s["home_1"]["mean"]
    assert s["ball"]["mean"] < 1e-9 and s["all_opponents"]["mean"] < 1e-9


def _wired(sign: float):
    """Scoring value 1 when the ball moves to the receiver's wing, read from the ego frame:
    the passer (next to the ball) sees the receiver on that side, the receiver sees the
    passer on the other side."""
    def fn(history):
        o = history[-1]
        vy = o["ball_ego_linear_velocity"][:, 1]
        mate_y = o["teammates"][:, 0, 1]
        near = np.linalg.norm(o["ball_ego_position"][:, :2], axis=1) < 3.0
        side = np.where(near, np.sign(mate_y), -np.sign(mate_y))
        value = sign * (np.sign(vy) == side).astype(float)
        return np.zeros((len(vy), 3)), np.ones((len(vy), 3)), value[:, None]
    return HistoryPolicy(fn, channels=("scoring",))


def test_a_value_wired_to_the_receiver_side_gives_pass_value_correlation_one(probe_env):
    result = pass_value_correlation(probe_env, _wired(1.0), episodes=3, velocities=4,
                                    angle=(40.0, 80.0), show_progress=False)
    s = result.summary()
    assert s["passer"]["pvc"] > 0.99 and s["receiver"]["pvc"] > 0.99
    assert result.towards.mean() == 0.5  # half the velocities go to each wing
    anti = pass_value_correlation(probe_env, _wired(-1.0), episodes=2, velocities=4,
                                  angle=(40.0, 80.0), show_progress=False).summary()
    assert anti["passer"]["pvc"] < -0.99


def test_pass_value_needs_a_scoring_channel(probe_env):
    with pytest.raises(ValueError, match="scoring"):
        pass_value_correlation(probe_env, _reads("ball_ego_position"), episodes=1,
                               velocities=2, show_progress=False)


def test_value_map_follows_the_ball_position(probe_env):
    def fn(history):
        x = history[-1]["ball_ego_position"][:, 0]
        return np.zeros((len(x), 3)), np.ones((len(x), 3)), x[:, None]
    values, xs, ys, base = value_map(probe_env, HistoryPolicy(fn, channels=("scoring",)),
                                     nx=4, ny=3, show_progress=False)
    assert values.shape == (3, 4, 2)
    assert np.all(np.diff(values[:, :, 0], axis=1) > 0)  # passer faces +x: ahead is larger
