"""Episode rules: the shoot contact budget, the kick-to-target window, the moving target."""

from __future__ import annotations

import numpy as np
import pytest

import drills
from drills.kick_to_target import sample_target
from drills.moving_target import sample_path
from football_env.rewards import channels_in
from tests.drills.helpers import THROW_STEPS, ZERO, place, run, throw_at_feet


def test_throw_gives_one_contact_step(shoot):
    shoot.reset(seed=0)
    throw_at_feet(shoot)
    touched = [shoot.step(ZERO)[4]["touched_ball"] for _ in range(8)]
    assert touched == [step == THROW_STEPS for step in range(1, 9)]


def test_shoot_contacts_within_budget_continue(shoot):
    shoot.reset(seed=0)
    throw_at_feet(shoot)
    _, _, terminated, _, info = run(shoot, THROW_STEPS)
    assert info["touches"] == 1 and not terminated
    assert shoot._observe()["touches_left"][0] == 2


def test_shoot_contact_beyond_budget_ends_episode(shoot):
    shoot.reset(seed=0)
    shoot.touches = 3  # budget spent, the ball (rolling at the player) is still live
    throw_at_feet(shoot)
    steps = [shoot.step(ZERO) for _ in range(THROW_STEPS)]
    assert [s[2] for s in steps] == [False] * (THROW_STEPS - 1) + [True]
    assert steps[-1][4]["touches"] == 4 and steps[-1][4]["fitness"] == 0.0
    with pytest.raises(RuntimeError, match="reset"):
        shoot.step(ZERO)


def test_shoot_goal_after_budget_does_not_count(shoot):
    shoot.reset(seed=0)
    shoot.touches = 4
    x = shoot.pitch.field_half_length - 0.1
    place(shoot, (0.0, -6.0, 0.0), ball=(x, 0.0), ball_vel=(6.0, 0.0, 0.0))
    _, _, terminated, _, info = shoot.step(ZERO)
    assert terminated and channels_in(info)["scoring"] == 0.0


def test_shoot_budget_spent_and_ball_at_rest_ends_episode(shoot):
    shoot.reset(seed=0)
    place(shoot, (0.0, -6.0, 0.0), ball=(0.0, 0.0))
    shoot.touches = 2
    assert not shoot.step(ZERO)[2]  # a contact left: play on
    shoot.touches = 3
    assert shoot.step(ZERO)[2]


def test_kick_window_and_settle_time():
    env = drills.KickToTargetEnv(window=(0.3, 0.3), settle_time=0.3)
    obs, info = env.reset(seed=1)
    assert info["window"] == pytest.approx(0.3) and info["window_open"]
    assert obs["window_remaining"][0] == pytest.approx(0.3)
    place(env, (0.0, -6.0, 0.0), ball=(0.0, 0.0))
    lengths = []
    for _ in range(30):
        obs, _, terminated, truncated, info = env.step(ZERO)
        lengths.append(info["window_open"])
        if terminated or truncated:
            break
    assert truncated and not terminated and env.step_count == 20  # 10 window + 10 settle
    assert lengths == [True] * 9 + [False] * 11
    assert obs["window_remaining"][0] == 0.0


def test_kick_touch_inside_window_is_allowed_after_it_terminates():
    env = drills.KickToTargetEnv(window=(0.3, 0.3), settle_time=3.0)
    env.reset(seed=1)
    throw_at_feet(env)  # contact on step THROW_STEPS, inside the 10-step window
    _, _, terminated, _, info = run(env, THROW_STEPS + 1)
    assert info["touched_ball"] is False and not terminated
    env.scene.place_ball((6.0, 6.0, 0.0))  # out of reach until the next throw
    run(env, 13 - env.step_count)
    assert env.step_count == 13 and not env.window_open
    throw_at_feet(env)
    steps = [env.step(ZERO) for _ in range(THROW_STEPS)]
    assert [s[2] for s in steps] == [False] * (THROW_STEPS - 1) + [True]


def test_kick_window_is_drawn_in_range():
    env = drills.KickToTargetEnv()
    windows = [env.reset(seed=s)[1]["window"] for s in range(30)]
    assert 2.0 <= min(windows) < 3.0 and 5.0 < max(windows) <= 6.0
    assert env._episode_steps() == env.window_steps + 100  # 3 s settle


def test_kick_target_is_distant_and_in_the_field(kick):
    for seed in range(20):
        _, info = kick.reset(seed=seed)
        distance = np.linalg.norm(info["target_position"] - kick.ball_xy())
        assert 5.0 - 1e-6 <= distance <= 12.0 + 1e-6
        assert np.all(np.abs(info["target_position"]) <= kick.field_room())


def test_sample_target_clips_when_nothing_fits():
    rng = np.random.default_rng(0)
    room = np.array([2.0, 1.0])
    target = sample_target(rng, np.zeros(2), (10.0, 12.0), room)
    assert np.all(np.abs(target) <= room)


def test_follow_target_observations_are_egocentric(follow):
    follow.reset(seed=0)
    place(follow, (1.0, 2.0, np.pi / 2))  # facing +y
    follow.target_start, follow.target_velocity = np.array([1.0, 5.0]), np.array([1.0, 0.0])
    obs = follow._observe()
    root = follow.scene.player_pos()[0]
    xmat = follow.scene.data.xmat[follow.scene.root_body[0]].reshape(3, 3)
    # World offset (target on the ground) expressed in the root frame: R^T (p - root).
    np.testing.assert_allclose(obs["target_ego_position"], xmat.T @ ([1.0, 5.0, 0.0] - root),
                               rtol=1e-5)
    assert np.linalg.norm(obs["target_ego_position"]) == pytest.approx(
        np.linalg.norm([1.0, 5.0, 0.0] - root), rel=1e-5)
    future = np.array([1.0, 5.0]) + np.outer(np.array([10, 20, 30, 40, 50]) * 0.03, [1.0, 0.0])
    future = np.concatenate([future, np.zeros((5, 1))], axis=1)
    np.testing.assert_allclose(obs["target_future_ego_positions"].reshape(5, 3),
                               (future - root) @ xmat,
                               rtol=1e-5, atol=1e-6)
    # Facing +y with the target 3 m ahead: mostly along the root's forward (local z) axis,
    # nothing sideways (local x); the root's slight pitch mixes in its 1.3 m height.
    assert obs["target_ego_position"][2] == pytest.approx(3.0, abs=0.25)
    assert obs["target_ego_position"][0] == pytest.approx(0.0, abs=1e-3)


@pytest.mark.parametrize("room", [np.array([15.0, 10.0]), np.array([4.0, 3.0])])
def test_sample_path_stays_in_the_field(room):
    rng = np.random.default_rng(0)
    for _ in range(300):
        start, velocity = sample_path(rng, (0.5, 2.0), 8.0, room)
        end = start + 8.0 * velocity
        assert np.all(np.abs(start) <= room + 1e-9) and np.all(np.abs(end) <= room + 1e-9)
        assert np.linalg.norm(velocity) <= 2.0 + 1e-9


def test_follow_episode_length_and_target_speed(follow):
    _, info = follow.reset(seed=5)
    assert 0.5 <= np.linalg.norm(info["target_velocity"]) <= 2.0
    _, _, terminated, truncated, _ = run(follow, 1000)
    assert truncated and not terminated and follow.step_count == 267  # 8 s / 30 ms


def test_dribble_starts_ball_on_target_and_player_near(dribble):
    for seed in range(5):
        obs, info = dribble.reset(seed=seed)
        np.testing.assert_allclose(dribble.ball_xy(), info["target_position"], atol=1e-9)
        gap = np.linalg.norm(dribble.player_xy() - dribble.ball_xy())
        assert 0.6 - 1e-6 <= gap <= 1.5 + 1e-6
