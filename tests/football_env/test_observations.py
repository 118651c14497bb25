"""Observation values from placed states."""

import mujoco
import numpy as np
import pytest

import football_env
from football_env import constants


@pytest.fixture(scope="module")
def env():
    env = football_env.parallel_env(pitch_half_size=(15.0, 11.0))
    env.reset(seed=0)
    return env


def _place(env, x, y, yaw, ball=(3.0, -1.0, 0.5)):
    scene = env.game.scene
    scene.place_walker(0, x, y, yaw)
    scene.place_ball(ball)
    mujoco.mj_forward(scene.model, scene.data)
    return env.game.observe()


@pytest.mark.parametrize("yaw", [0.0, 0.9, -2.4])
def test_arena_points_in_the_heading_frame_are_exact(env, yaw):
    obs = _place(env, 2.0, 1.5, yaw)
    root = env.game.scene.player_pos()[0, :2]
    c, s = np.cos(yaw), np.sin(yaw)

    def heading(point):
        d = np.asarray(point) - root
        return np.array([c * d[0] + s * d[1], -s * d[0] + c * d[1]])  # (forward, left)

    length = 15.0
    half_goal = constants.GOAL_SIZE[1]
    field = (15.0 - 2 * constants.GOAL_SIZE[0], 11.0 - 2 * constants.GOAL_SIZE[0])
    np.testing.assert_allclose(obs["opponent_goal_back_left"][0], heading((length, half_goal)),
                               atol=1e-4)
    np.testing.assert_allclose(obs["team_goal_back_right"][0], heading((-length, -half_goal)),
                               atol=1e-4)
    np.testing.assert_allclose(obs["field_front_left"][0], heading(field), atol=1e-4)
    # away players see the pitch mirrored: their opponent goal is the home goal
    away_root = env.game.scene.player_pos()[2]
    distance = np.linalg.norm(obs["opponent_goal_mid"][2])
    expected = np.linalg.norm(np.array([-length + constants.GOAL_SIZE[0], 0.0,
                                        constants.GOAL_SIZE[2]]) - away_root)
    assert distance == pytest.approx(expected, rel=1e-5)


def test_ball_ego_position_is_the_ball_in_the_root_inertial_frame(env):
    """dm_control reads it from a ``framepos`` sensor referenced to the root body,
    which MuJoCo expresses in the body's inertial frame (``xipos``, ``ximat``)."""
    obs = _place(env, 0.0, 0.0, 0.3, ball=(2.0, 1.0, 0.5))
    scene = env.game.scene
    d, root = scene.data, scene.root_body[0]
    expected = (scene.ball_pos() - d.xipos[root]) @ d.ximat[root].reshape(3, 3)
    np.testing.assert_allclose(obs["ball_ego_position"][0], expected, atol=1e-5)
    assert np.linalg.norm(obs["ball_ego_position"][0]) == pytest.approx(
        np.linalg.norm(scene.ball_pos() - d.xipos[root]), rel=1e-5)


def test_arena_frame_is_validated():
    with pytest.raises(ValueError, match="arena_frame"):
        football_env.parallel_env(arena_frame="north_up")
