"""The info contract: the same keys with the same types at reset and every step, and the
match result on the episode's last step (paper, "Learning Framework", "General Training
Setup")."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from football_env.rewards import CHANNEL_KEY_PREFIX, CHANNELS, channel_key, channels_in
from tests.football_env.helpers import PITCH, placed_env, still

FIELD_X = PITCH[0] - 2 * 0.61
#: key -> (type, dtype, shape) of every info value (dtype and shape for arrays only).
CONTRACT = {
    "score": (np.ndarray, np.int64, (2,)),
    "physics_unstable": (bool, None, None),
    "touched_ball": (bool, None, None),
    "fallen": (bool, None, None),
    "touches": (np.ndarray, np.bool_, (4,)),
    "possession": (int, None, None),
    "goal_team": (int, None, None),
    "goal_scorer": (int, None, None),
    "match_result": (int, None, None),
    **{channel_key(c): (float, None, None) for c in CHANNELS},
}


def assert_contract(info: dict) -> None:
    assert set(info) == set(CONTRACT)
    for key, (kind, dtype, shape) in CONTRACT.items():
        assert type(info[key]) is kind, (key, type(info[key]))
        if dtype is not None:
            assert info[key].dtype == dtype and info[key].shape == shape, key
    assert list(channels_in(info)) == list(CHANNELS)
    assert all(type(v) is float for v in channels_in(info).values())


def goal_env(direction: int = 1, **kwargs):
    """Ball rolling into the away goal (direction +1) or the home goal (-1)."""
    return placed_env((direction * (FIELD_X - 1.0), 0.0, 0.5),
                      ball_vel=(direction * 8.0, 0.0, 0.0), **kwargs)


def test_reset_and_every_step_share_keys_and_types_across_a_goal():
    env = goal_env(time_limit=1.2)
    _, infos = env.reset(seed=0)
    for info in infos.values():
        assert_contract(info)
        assert info["score"].tolist() == [0, 0] and not info["touches"].any()
        assert (info["possession"], info["goal_team"], info["goal_scorer"],
                info["match_result"]) == (-1, -1, -1, 0)
        assert set(channels_in(info).values()) == {0.0}
    goals = 0
    while env.agents:
        _, _, _, _, infos = env.step(still(env))
        for info in infos.values():
            assert_contract(info)
        goals += infos["home_0"]["goal_team"] == 0
    assert goals >= 1  # the goal step kept the types too
    with pytest.raises(ValueError, match="read-only"):
        infos["home_0"]["score"][0] = 5  # shared between agents: not writable


def test_match_result_on_time_limit_after_a_goal():
    env = goal_env(time_limit=1.2)
    env.reset(seed=0)
    results = []
    while env.agents:
        _, rewards, _, truncs, infos = env.step(still(env))
        results.append({a: i["match_result"] for a, i in infos.items()})
    assert all(set(r.values()) == {0} for r in results[:-1])  # 0 until the last step
    home, away = infos["home_0"]["score"]  # each kick-off rolls the ball in again
    assert home >= 1 and away == 0 and all(truncs.values())
    assert results[-1] == {"home_0": 1, "home_1": 1, "away_0": -1, "away_1": -1}
    assert channels_in(infos["away_1"])["match_result"] == -1.0
    channels = channels_in(infos["home_0"])  # the env reward stays the game reward
    assert rewards["home_0"] == channels["scoring"] + channels["conceding"]


def test_terminate_on_goal_gives_the_scorers_the_win():
    env = goal_env(direction=-1, terminate_on_goal=True)
    env.reset(seed=0)
    while env.agents:
        _, rewards, terms, _, infos = env.step(still(env))
    assert all(terms.values()) and infos["away_0"]["goal_team"] == 1
    assert {a: i["match_result"] for a, i in infos.items()} == {
        "home_0": -1, "home_1": -1, "away_0": 1, "away_1": 1}
    assert rewards["away_0"] == 1.0


def test_draw_and_physics_blow_up_use_the_score_at_that_moment():
    env = placed_env((0.0, 0.0, 0.5), time_limit=0.3)
    env.reset(seed=0)
    while env.agents:
        _, _, _, _, infos = env.step(still(env))
    assert {i["match_result"] for i in infos.values()} == {0}  # 0-0: a draw
    env.reset(seed=0)
    env.game.goals[:] = (0, 2)  # as if away had scored twice
    env.game.scene.data.qvel[:] = 1e12
    _, _, _, truncs, infos = env.step(still(env))
    assert all(truncs.values()) and infos["home_0"]["physics_unstable"]
    assert infos["home_0"]["match_result"] == -1 and infos["away_1"]["match_result"] == 1


def test_state_is_float32_like_the_observations():
    env = placed_env((0.0, 0.0, 0.5))
    obs, _ = env.reset(seed=0)
    assert env.state_space.dtype == np.float32 and env.state().dtype == np.float32
    assert env.state_space.contains(env.state())
    assert {v.dtype for v in obs["home_0"].values()} == {np.dtype(np.float32)}


def test_gymnasium_vector_env_with_a_goal_in_one_sub_env_only():
    """Gymnasium builds each info array from the first sub-env's value: a goal in one
    sub-env must not change any type (issue: ``AttributeError`` / ``{1: None}`` before)."""
    def make(goal: bool):
        ball = (FIELD_X - 1.0, 0.0, 0.5) if goal else (-3.0, 0.0, 0.5)
        speed = 8.0 if goal else 0.0

        def spawner(game, rng):
            for i in range(game.scene.num_players):
                game.scene.place_walker(i, -8.0 + 2.5 * i, -9.0, 0.0)
            game.scene.place_ball(ball, (speed, 0.0, 0.0))
        return lambda: gym.make("HumanoidFootball-v0", spawner=spawner, pitch_half_size=PITCH,
                                time_limit=0.9)

    envs = gym.vector.SyncVectorEnv([make(False), make(True)])
    try:
        envs.reset(seed=[0, 1])
        seen = []
        for _ in range(20):
            _, _, _, _, infos = envs.step(np.zeros((2, 56), np.float32))
            seen.append(infos["goal_team"].copy())
            assert infos["score"].shape == (2, 2) and infos["touches"].shape == (2, 4)
        assert np.stack(seen)[:, 1].max() == 0 and np.stack(seen)[:, 0].max() == -1
    finally:
        envs.close()


def test_channel_keys_are_flat_and_read_back_in_order():
    assert CHANNEL_KEY_PREFIX == "reward_" and channel_key("territory") == "reward_territory"
    info = {"score": 1, "reward_b": 2.0, "fitness": 0.5, "reward_a": 1.0, "reward": 9.0}
    assert list(channels_in(info).items()) == [("b", 2.0), ("a", 1.0)]  # "reward": not one
    assert channels_in({}) == {}
    _, infos = goal_env().reset(seed=0)
    # numeric values only (no nested dict): what TorchRL's PettingZooWrapper tensorizes
    assert not any(isinstance(v, dict) for v in infos["home_0"].values())
