"""The game's rules: goals, restarts, the ball-only boundary, time limit."""

import numpy as np
import pytest

from football_env import constants
from football_env.rewards import channels_in
from tests.football_env.helpers import PITCH, placed_env, still

FIELD_X = PITCH[0] - 2 * constants.GOAL_SIZE[0]
FIELD_Y = PITCH[1] - 2 * constants.GOAL_SIZE[0]


def _play_until_goal(env, steps=60):
    for _ in range(steps):
        _, rewards, terms, truncs, infos = env.step(still(env))
        if infos["home_0"]["goal_team"] >= 0:
            return rewards, terms, infos
    raise AssertionError("no goal")


@pytest.mark.parametrize("direction, scorer", [(1, "home"), (-1, "away")])
def test_ball_across_goal_line_scores_for_the_right_team_and_restarts(direction, scorer):
    ball = (direction * (FIELD_X - 1.0), 0.0, 0.5)
    env = placed_env(ball, ball_vel=(direction * 8.0, 0.0, 0.0))
    env.reset(seed=0)
    rewards, terms, infos = _play_until_goal(env)
    sign = 1.0 if scorer == "home" else -1.0
    assert rewards == {"home_0": sign, "home_1": sign, "away_0": -sign, "away_1": -sign}
    assert infos["home_0"]["goal_team"] == (0 if scorer == "home" else 1)
    assert infos["home_0"]["goal_scorer"] == -1  # nobody touched the ball
    assert channels_in(infos["away_0"])["scoring" if scorer == "away" else "conceding"] != 0
    assert not any(terms.values()) and env.agents  # play continues
    # restart: the kick-off placed the ball back where the spawner puts it, at rest
    np.testing.assert_allclose(env.match_state()["ball_pos"][:2], ball[:2], atol=1e-6)
    assert infos["home_0"]["score"].tolist() == ([1, 0] if scorer == "home" else [0, 1])
    assert env.match_state()["last_touch"] == -1


def test_terminate_on_goal_ends_the_episode():
    env = placed_env((FIELD_X - 1.0, 0.0, 0.5), ball_vel=(8.0, 0.0, 0.0), terminate_on_goal=True)
    env.reset(seed=0)
    _, terms, _ = _play_until_goal(env)
    assert all(terms.values()) and env.agents == []


def test_ball_bounces_off_the_touch_line():
    env = placed_env((0.0, FIELD_Y - 2.0, 0.2), ball_vel=(0.0, 6.0, 0.0))
    env.reset(seed=0)
    ys, vys = [], []
    for _ in range(40):
        env.step(still(env))
        state = env.match_state()
        ys.append(state["ball_pos"][1])
        vys.append(state["ball_vel"][1])
    assert max(ys) < FIELD_Y  # never beyond the line
    assert min(vys) < -1.0  # came back


def test_ball_bounces_off_the_goal_line_beside_the_goal():
    y = constants.GOAL_SIZE[1] + 1.5  # beside the goal mouth
    env = placed_env((FIELD_X - 2.0, y, 0.2), ball_vel=(6.0, 0.0, 0.0))
    env.reset(seed=0)
    xs = []
    for _ in range(40):
        _, _, _, _, infos = env.step(still(env))
        assert infos["home_0"]["goal_team"] == -1
        xs.append(env.match_state()["ball_pos"][0])
    assert max(xs) < FIELD_X and xs[-1] < max(xs) - 0.2


def test_players_may_cross_the_lines_up_to_the_hoardings():
    outside = FIELD_Y + 0.8  # between the touch line and the hoarding
    players = [(0.0, outside, 0.0), (-6.0, -6.0, 0.0), (6.0, -6.0, 0.0), (3.0, 6.0, 0.0)]
    env = placed_env((-5.0, 0.0, 0.5), players=players)
    env.reset(seed=0)
    scene = env.game.scene
    for step in range(10):
        env.step(still(env))
        d = scene.data
        pairs = d.contact.geom[: d.ncon]
        in_box = np.isin(pairs, scene.box_geom)
        assert not (in_box & (scene.geom_player[pairs[:, ::-1]] >= 0)).any()
        if step < 3:  # before the unpowered body has slumped
            assert env.match_state()["player_pos"][0, 1] > FIELD_Y


def test_time_limit_truncates_every_agent():
    env = placed_env((0.0, 0.0, 0.5), time_limit=0.3)
    env.reset(seed=0)
    for step in range(10):
        _, _, terms, truncs, _ = env.step(still(env))
        if step < 9:
            assert not any(truncs.values())
    assert all(truncs.values()) and not any(terms.values())
    with pytest.raises(RuntimeError, match="reset"):
        env.step(still(env))


def test_touches_set_possession():
    # player home_0 stands right where the ball rolls
    players = [(3.0, 0.0, 0.0), (-8.0, -9.0, 0.0), (-3.0, -9.0, 0.0), (2.0, -9.0, 0.0)]
    env = placed_env((0.0, 0.0, 0.2), ball_vel=(5.0, 0.0, 0.0), players=players)
    env.reset(seed=0)
    seen = np.zeros(4, dtype=bool)
    for _ in range(30):
        _, _, _, _, infos = env.step(still(env))
        seen |= infos["home_0"]["touches"]
    assert seen[0]  # home_0, in possible_agents order
    assert infos["away_0"]["possession"] == 0  # home
    assert env.match_state()["last_touch"] == 0
