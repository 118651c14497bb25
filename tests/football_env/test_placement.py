"""``reset(options=...)`` places the kick-off (contract 6: counterfactual analyses)."""

from __future__ import annotations

import numpy as np
import pytest

import football_env

PITCH = (15.0, 11.0)


@pytest.fixture(scope="module")
def env():
    return football_env.parallel_env(pitch_half_size=PITCH, time_limit=0.6)


def test_given_entries_replace_the_spawners(env):
    players = np.array([[-5.0, 0.0], [-3.0, 4.0], [5.0, 0.0], [3.0, -4.0]])
    yaws = np.array([0.0, 0.5, np.pi, -2.0])
    env.reset(seed=0, options={"ball_pos": (1.0, -2.0, 0.3), "player_pos": players,
                               "player_yaw": yaws})
    state = env.match_state()
    np.testing.assert_allclose(state["ball_pos"], (1.0, -2.0, 0.3), atol=1e-9)
    np.testing.assert_allclose(state["player_pos"][:, :2], players, atol=1e-9)
    scene = env.game.scene
    got = np.array([scene.walker_yaw(i) for i in range(4)])
    np.testing.assert_allclose(np.angle(np.exp(1j * (got - yaws))), 0.0, atol=1e-9)
    assert not state["touch"].any() and (state["ball_vel"] == 0).all()


def test_a_subset_keeps_the_rest_of_the_spawners_kick_off(env):
    env.reset(seed=3)
    sampled = env.match_state()
    yaws = [env.game.scene.walker_yaw(i) for i in range(4)]
    env.reset(seed=3, options={"ball_pos": (2.0, 2.0)})
    placed = env.match_state()
    np.testing.assert_allclose(placed["ball_pos"], (2.0, 2.0, sampled["ball_pos"][2]), atol=1e-9)
    np.testing.assert_array_equal(placed["player_pos"], sampled["player_pos"])
    env.reset(seed=3, options={"player_pos": np.zeros((4, 2)) + [[0, 0], [0, 3], [0, 6], [0, 9]]})
    np.testing.assert_allclose([env.game.scene.walker_yaw(i) for i in range(4)], yaws, atol=1e-9)
    np.testing.assert_array_equal(env.match_state()["ball_pos"], sampled["ball_pos"])


def test_placed_episodes_play_on_deterministically(env):
    options = {"ball_pos": (0.0, 0.0), "player_pos": [[-1.0, 0.0], [-4, 3], [1.0, 0.0], [4, 3]]}

    def rollout():
        env.reset(seed=1, options=options)
        for _ in range(5):
            obs, *_ = env.step({a: np.full(56, 0.2) for a in env.agents})
        return obs["home_0"]["ball_ego_position"]

    np.testing.assert_array_equal(rollout(), rollout())


@pytest.mark.parametrize(("options", "match"), [
    ({"ball_pos": (0.0,)}, r"ball_pos.*shape \(2,\) or \(3,\)"),
    ({"ball_pos": (np.nan, 0.0)}, "must be finite"),
    ({"ball_pos": (PITCH[0], 0.0)}, "ball_pos .* must be inside the field"),
    ({"player_pos": np.zeros((3, 2))}, r"player_pos.*shape \(4, 2\)"),
    ({"player_pos": np.full((4, 2), 30.0)}, "player_pos must be inside the arena"),
    ({"player_yaw": ["a"] * 4}, "player_yaw"),
])
def test_bad_placements_are_rejected(env, options, match):
    with pytest.raises(ValueError, match=match):
        env.reset(seed=0, options=options)


def test_unknown_option_keys_are_ignored_with_a_warning(env):
    """PettingZoo's and Gymnasium's API tests pass made-up options: ignored, but said."""
    with pytest.warns(UserWarning, match=r"\['ball_position'\] ignored"):
        env.reset(seed=0, options={"ball_position": (0.0, 0.0)})
    with pytest.raises(TypeError, match="options must be a dict"):
        env.reset(seed=0, options=[1, 2])
