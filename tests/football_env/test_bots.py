"""Scripted BoxHead bots and the policy registry (football_env.bots, football_env.policies)."""

import numpy as np
import pytest

import football_env
from football_env import bots
from football_env.policies import resolve_policy, team_policies


def _obs(ball, goal=(10.0, 0.0), own=(-10.0, 0.0)):
    """A BoxHead observation with the keys the bots read (egocentric, at rest)."""
    return {"ball_ego_position": np.array([*ball, 0.0]),
            "opponent_goal_mid": np.array([*goal, 0.0]),
            "team_goal_mid": np.array([*own, 0.0]),
            "sensors_gyro": np.zeros(3), "world_zaxis": np.array([0.0, 0.0, 1.0]),
            "sensors_velocimeter": np.zeros(3)}


def test_shooter_behind_the_ball_drives_through_it_and_goes_round_it_from_the_front():
    shooter = bots.make_bot("chaser_shooter")
    roll, steer, _ = shooter(_obs(ball=(2.0, 0.0)))  # ball straight between me and the goal
    assert roll == -1.0 and abs(steer) < 0.05  # full speed ahead (negative roll = forward)
    # ball behind me, goal beyond it: never drive straight back through the ball
    roll, steer, _ = shooter(_obs(ball=(-2.0, 0.0), goal=(-12.0, 0.0)))
    assert roll > -0.5 or abs(steer) > 0.5
    # the ball is between me and my own goal: go round it (aim point beside the ball)
    ball = np.array([2.0, 0.0])
    view = bots.View.of(_obs(ball=ball, goal=(-8.0, 0.0)))
    action = bots.shoot_at(view, view.goal)
    assert abs(action[1]) > 0.2  # turning off the line through the ball


def test_defender_holds_a_post_between_ball_and_own_goal():
    defender = bots.make_bot("defender")
    # ball 22 m upfield, own goal 2 m behind: its post is 6 m out on the goal-ball line
    roll, steer, _ = defender(_obs(ball=(20.0, 0.0), own=(-2.0, 0.0)))
    assert roll < -0.5 and abs(steer) < 0.05
    # standing on its post it stays, facing the ball
    roll, _, _ = defender(_obs(ball=(20.0, 0.0), own=(-6.0, 0.0)))
    assert roll == 0.0
    # a nearby ball with the defender goal-side of it: it clears (drives at the ball)
    roll, _, _ = defender(_obs(ball=(1.5, 0.0), own=(-6.0, 0.0)))
    assert roll < -0.5


def test_bots_check_walker_and_observation():
    humanoid = football_env.parallel_env(team_size=1)
    with pytest.raises(ValueError, match="BoxHead"):
        resolve_policy("chaser", humanoid, "home_0")
    with pytest.raises(ValueError, match="BoxHead"):
        bots.make_bot("defender", humanoid.action_space("home_0"))
    with pytest.raises(ValueError, match="unknown policy 'kicker'"):
        resolve_policy("kicker", humanoid, "home_0")
    with pytest.raises(FileNotFoundError, match="nothing.json"):
        resolve_policy("/no/such/nothing.json", humanoid, "home_0")
    with pytest.raises(TypeError, match="Dict observations"):
        bots.make_bot("chaser")(np.zeros(30))
    random = resolve_policy("random", humanoid, "home_0", seed=0)
    assert humanoid.action_space("home_0").contains(random(None))


def test_team_policies_in_player_order_repeat_for_larger_teams():
    env = football_env.parallel_env(team_size=3, walker="boxhead")
    team = team_policies("chaser_shooter,defender", env, "away")
    assert [p.name for p in team.values()] == ["chaser_shooter", "defender", "chaser_shooter"]
    assert list(team) == ["away_0", "away_1", "away_2"]


def test_chaser_shooter_scores_against_an_idle_opponent():
    env = football_env.parallel_env(team_size=1, walker="boxhead", time_limit=15.0,
                                    terminate_on_goal=True)
    shooter = bots.make_bot("chaser_shooter", env.action_space("home_0"))
    obs, infos = env.reset(seed=3)
    while env.agents:
        obs, _, _, _, infos = env.step({"home_0": shooter(obs["home_0"]),
                                        "away_0": np.array([0.0, 0.0, -1.0])})
    assert tuple(infos["home_0"]["score"]) == (1, 0)


def test_policy_files_need_the_exported_policy_loader(tmp_path, monkeypatch):
    """Exported policies load through baselines.policy (imported only then); without it the
    error says what is missing instead of a bare ModuleNotFoundError."""
    import sys

    (tmp_path / "team.json").write_text("{}")
    (tmp_path / "team.safetensors").write_bytes(b"")
    monkeypatch.setitem(sys.modules, "baselines.policy", None)  # as if not installed
    env = football_env.parallel_env(team_size=1, walker="boxhead")
    with pytest.raises(ModuleNotFoundError, match="needs baselines.policy"):
        resolve_policy(str(tmp_path / "team"), env, "home_0")


def test_a_bot_driving_without_moving_backs_off_and_comes_again():
    """Pressed against another player (it drives, the velocimeter reads zero): after
    STUCK_SECONDS it reverses turning to a seeded side, then takes up its approach again."""
    chaser = bots.make_bot("chaser", seed=4)
    blocked = _obs(ball=(6.0, 0.0))  # the ball ahead, the bot not moving
    steps = bots._steps(bots.STUCK_SECONDS)
    for _ in range(steps):
        assert chaser.escapes == 0
        assert chaser(blocked)[0] < 0  # still driving at the ball
    assert chaser.escapes == 1  # from the next step on it changes its approach
    escape = [chaser(blocked) for _ in range(bots._steps(bots.ESCAPE_SECONDS))]
    assert escape[0][0] > 0 and abs(escape[0][1]) > 0.5  # reverse, turning
    assert escape[0][2] > 0 and escape[-1][2] < 0  # kicking while it backs off
    assert chaser(blocked)[0] < 0  # the approach again
    # deterministic given the seed: the same side after a reset, both sides over seeds
    sides = set()
    for seed in range(6):
        bot = bots.make_bot("chaser", seed=seed)
        first = [bot(blocked)[1] for _ in range(steps + 1)][-1]
        bot.reset()
        assert [bot(blocked)[1] for _ in range(steps + 1)][-1] == first
        sides.add(np.sign(first))
    assert sides == {-1.0, 1.0}


def test_a_bot_beside_a_still_ball_it_cannot_move_changes_its_approach():
    """The ball pinned in a corner: the bot stands at it, nothing moves (the defender on its
    post facing a far ball does not count: the ball is not beside it)."""
    shooter = bots.make_bot("chaser_shooter")
    pinned = _obs(ball=(0.5, 0.4), goal=(-10.0, 0.0))
    for _ in range(bots._steps(bots.IDLE_BALL_SECONDS)):
        shooter(pinned)
    assert shooter.escapes == 1
    defender = bots.make_bot("defender")
    for _ in range(2 * bots._steps(bots.IDLE_BALL_SECONDS)):
        defender(_obs(ball=(20.0, 0.0), own=(-6.0, 0.0)))
    assert defender.escapes == 0


def test_the_default_match_no_longer_locks_up():
    """The main command's match (2v2, chaser_shooter + defender a side), seed 0: the shooters
    used to lock shoulder to shoulder 6 m from a ball lying still from 13 s to the end."""
    from baselines.league.evaluation import evaluate

    (record,) = evaluate("chaser_shooter,defender", "chaser_shooter,defender", matches=1,
                         seconds=25.0, first_seed=0, team_size=2)
    assert record.longest_ball_still < 5.0 and record.stall_share < 0.15
