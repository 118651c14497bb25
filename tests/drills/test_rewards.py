"""Every drill channel against a value computed by hand from a placed state."""

from __future__ import annotations

import numpy as np
import pytest

from football_env import constants
from football_env.rewards import RewardChannels, channels_in
from tests.drills.helpers import ZERO, place


def football_player_to_ball(env) -> float:
    return float(RewardChannels(env.scene).compute(0, -1)["velocity_player_to_ball"][0])


def test_follow_close_to_target(follow):
    follow.reset(seed=0)
    place(follow, (0.0, 0.0, 0.0))
    follow.target_start, follow.target_velocity = np.array([3.0, 4.0]), np.zeros(2)
    _, reward, _, _, info = follow.step(ZERO)
    player = follow.scene.player_pos()[0, :2]
    exact = np.exp(-0.5 * np.linalg.norm(player - [3.0, 4.0]))
    assert channels_in(info) == {"close_to_target": pytest.approx(exact, rel=1e-12)}
    assert reward == info["fitness"] == pytest.approx(exact, rel=1e-12)
    assert reward == pytest.approx(np.exp(-2.5), abs=5e-3)  # 5 m away, barely moved


def test_follow_target_moves_at_fixed_velocity(follow):
    follow.reset(seed=0)
    follow.target_start, follow.target_velocity = np.array([1.0, -2.0]), np.array([1.0, 0.5])
    for _ in range(10):
        _, _, _, _, info = follow.step(ZERO)
    np.testing.assert_allclose(info["target_position"], [1.3, -1.85])


def test_dribble_channels(dribble):
    dribble.reset(seed=0)
    place(dribble, (-5.0, -5.0, 0.0), ball=(2.0, 0.0), ball_vel=(0.0, 2.0, 0.0))
    dribble.target_start, dribble.target_velocity = np.array([2.0, 3.0]), np.zeros(2)
    _, reward, _, _, info = dribble.step(ZERO)
    ch = channels_in(info)
    ball = dribble.scene.ball_pos()[:2]
    assert ch["ball_close_to_target"] == pytest.approx(
        np.exp(-0.5 * np.linalg.norm(ball - [2.0, 3.0])), rel=1e-12)
    assert ch["ball_close_to_target"] == pytest.approx(np.exp(-0.5 * 2.94), abs=0.01)
    vel = dribble.scene.ball_vel()[:2]
    towards = ([2.0, 3.0] - ball) / np.linalg.norm([2.0, 3.0] - ball)
    assert ch["velocity_ball_to_target"] == pytest.approx(np.dot(towards, vel), rel=1e-6)
    assert 1.0 < ch["velocity_ball_to_target"] <= 2.0  # sliding friction slows it at first
    # The root's linear cvel projected on the unit vector from the player to the ball.
    root = dribble.scene.root_body[0]
    to_ball = ball - dribble.scene.data.xpos[root, :2]
    by_hand = np.dot(to_ball / np.linalg.norm(to_ball), dribble.scene.data.cvel[root, 3:5])
    assert ch["velocity_player_to_ball"] == pytest.approx(by_hand, rel=1e-6)
    assert ch["velocity_player_to_ball"] == pytest.approx(football_player_to_ball(dribble))
    assert reward == info["fitness"] == ch["ball_close_to_target"]


def test_dribble_shaping_weights_enter_the_reward():
    import drills

    env = drills.DribbleEnv(shaping_weights={"velocity_player_to_ball": 0.5})
    env.reset(seed=3)
    _, reward, _, _, info = env.step(ZERO)
    ch = channels_in(info)
    assert reward == pytest.approx(ch["ball_close_to_target"] + 0.5 * ch["velocity_player_to_ball"])
    with pytest.raises(ValueError, match="unknown channels"):
        drills.DribbleEnv(shaping_weights={"scoring": 1.0})


def test_shoot_scoring_and_velocity_to_goal(shoot):
    shoot.reset(seed=0)
    x = shoot.pitch.field_half_length - 0.1
    place(shoot, (0.0, -6.0, 0.0), ball=(x, 0.0), ball_vel=(6.0, 0.0, 0.0))
    _, reward, terminated, truncated, info = shoot.step(ZERO)
    ch = channels_in(info)
    assert ch["scoring"] == 1.0 and info["fitness"] == 1.0 and info["goal"] == 1
    assert terminated and not truncated
    depth, _, height = constants.GOAL_SIZE
    centre = np.array([shoot.pitch.half_length - depth, 0.0, height])
    ball, vel = shoot.scene.ball_pos(), shoot.scene.ball_vel()
    by_hand = np.dot((centre - ball) / np.linalg.norm(centre - ball), vel)
    assert ch["velocity_ball_to_goal"] == pytest.approx(by_hand, rel=1e-6)
    assert ch["velocity_ball_to_goal"] > 4.0
    assert reward == pytest.approx(1.0 + ch["velocity_ball_to_goal"])
    assert ch["velocity_player_to_ball"] == pytest.approx(football_player_to_ball(shoot))


def test_shoot_own_goal_ends_without_score(shoot):
    shoot.reset(seed=0)
    x = -(shoot.pitch.field_half_length - 0.1)
    place(shoot, (0.0, -6.0, 0.0), ball=(x, 0.0), ball_vel=(-6.0, 0.0, 0.0))
    _, _, terminated, _, info = shoot.step(ZERO)
    assert terminated and info["goal"] == -1
    assert channels_in(info)["scoring"] == 0.0 and info["fitness"] == 0.0
    assert channels_in(info)["velocity_ball_to_goal"] < 0


def test_kick_to_target_channels(kick):
    kick.reset(seed=0)
    place(kick, (-5.0, -5.0, 0.0), ball=(0.0, 0.0), ball_vel=(3.0, 0.0, 0.0))
    kick.target = np.array([5.0, 0.0])
    _, reward, _, _, info = kick.step(ZERO)
    ch = channels_in(info)
    ball = kick.scene.ball_pos()[:2]
    assert ch["ball_close_to_target"] == pytest.approx(
        np.exp(-0.2 * np.linalg.norm(ball - [5.0, 0.0])), rel=1e-12)
    assert ch["ball_close_to_target"] == pytest.approx(np.exp(-0.2 * 4.91), abs=0.01)
    vel = kick.scene.ball_vel()[:2]
    towards = ([5.0, 0.0] - ball) / np.linalg.norm([5.0, 0.0] - ball)
    assert ch["velocity_ball_to_target"] == pytest.approx(np.dot(towards, vel), rel=1e-6)
    assert 2.0 < ch["velocity_ball_to_target"] <= 3.0
    assert ch["velocity_player_to_ball"] == pytest.approx(football_player_to_ball(kick))
    assert reward == info["fitness"] == ch["ball_close_to_target"]
