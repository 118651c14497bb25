"""The two sides play the same game: a state turned by 180 degrees about the centre spot,
with the players' roles swapped, gives the away player what the home player saw.

Observations are egocentric and the arena keys name goals by team, so one policy plays
either side (the league's agents alternate sides); a sign or index slip on one side would
teach a shared policy two opposite directions.
"""

import mujoco
import numpy as np
import pytest

import football_env


def _step_from(env, home, away, ball, ball_vel):
    scene = env.game.scene
    scene.data.qvel[:] = 0.0
    scene.place_walker(0, *home)
    scene.place_walker(1, *away)
    scene.place_ball(ball, ball_vel)
    mujoco.mj_forward(scene.model, scene.data)
    actions = {a: np.linspace(-0.6, 0.6, env.action_space(a).shape[0], dtype=np.float32)
               for a in env.agents}
    obs, rewards, _, _, infos = env.step(actions)
    return obs, rewards, infos


def _turned(x, y, yaw):
    return -x, -y, yaw + np.pi


@pytest.mark.parametrize("walker", ["boxhead", "humanoid"])
def test_away_player_in_the_turned_state_sees_what_home_saw(walker):
    env = football_env.parallel_env(walker=walker, team_size=1)
    env.reset(seed=3)
    home, away = (2.0, 1.5, 0.4), (-3.0, 0.5, 2.0)
    ball, ball_vel = (4.0, -1.0, 0.3), (2.0, 1.0, 0.0)
    obs, rewards, infos = _step_from(env, home, away, ball, ball_vel)
    obs_t, rewards_t, infos_t = _step_from(
        env, _turned(*away), _turned(*home), (-ball[0], -ball[1], ball[2]),
        (-ball_vel[0], -ball_vel[1], 0.0))
    for key, value in obs["home_0"].items():
        np.testing.assert_allclose(obs_t["away_0"][key], value, atol=1e-4, err_msg=key)
    assert rewards_t["away_0"] == rewards["home_0"]
    channels = [k for k in infos["home_0"] if k.startswith("reward_")]
    assert infos["home_0"]["reward_velocity_ball_to_goal"] > 0.5  # towards the away goal
    for key in channels:
        assert infos_t["away_0"][key] == pytest.approx(infos["home_0"][key], abs=1e-6), key
