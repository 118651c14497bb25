"""Bad input: constructor keywords rejected up front (naming the keyword and the accepted
range), actions of the wrong kind rejected before anything moves."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import football_env
from football_env.validation import check_action


@pytest.mark.parametrize(("kwargs", "error", "match"), [
    ({"time_limit": float("inf")}, ValueError, r"time_limit must be a finite number.*0\.03"),
    ({"time_limit": float("nan")}, ValueError, "time_limit"),
    ({"time_limit": 0.001}, ValueError, r"time_limit.*one control step"),
    ({"time_limit": "45"}, TypeError, "time_limit"),
    ({"physics_timestep": 0}, ValueError, "physics_timestep must be a finite number"),
    ({"physics_timestep": float("nan")}, ValueError, "physics_timestep"),
    ({"physics_timestep": 0.007}, ValueError, r"physics_timestep \(0\.007 s\) must divide"),
    ({"pitch_half_size": (20.0,)}, ValueError, r"pitch_half_size must be \(half_length"),
    ({"pitch_half_size": (1e6, 20.0)}, ValueError, r"half_width <= half_length <= 50\.67"),
    ({"pitch_half_size": (103.5, 60.0)}, ValueError, "the largest arena the env samples"),
    ({"pitch_half_size": (2.22, 4.05)}, ValueError, "longer than wide"),
    ({"pitch_half_size": (20.0, 0.5)}, ValueError, r"4\.05 <= half_width"),
    ({"walker": "boxhead", "walker_version": "2020"}, ValueError,
     "walker_version applies to walker='humanoid' only"),
    ({"pitch_half_size": "big"}, ValueError, "pitch_half_size"),
    ({"spawner": None}, TypeError, r"spawner must be a callable spawner\(game, rng\)"),
    ({"team_size": True}, TypeError, r"team_size must be an integer in \[1, 11\]"),
    ({"team_size": 2.0}, TypeError, "team_size"),
    ({"team_size": 12}, ValueError, r"team_size must be an integer in \[1, 11\]"),
    ({"terminate_on_goal": "yes"}, TypeError, "terminate_on_goal must be True or False"),
    ({"flatten_observations": 1}, TypeError, "flatten_observations must be True or False"),
    ({"render_width": -640}, ValueError, r"render_width must be an integer in \[1, 8192\]"),
    ({"render_height": 0}, ValueError, "render_height"),
    ({"render_mode": "video"}, ValueError, "render_mode must be one of"),
    ({"walker": "robot"}, ValueError, "walker must be one of"),
    ({"walker_version": "2021"}, ValueError, "walker_version must be one of"),
    ({"arena_frame": "north_up"}, ValueError, "arena_frame must be one of"),
])
def test_constructor_keywords_are_validated_up_front(kwargs, error, match):
    with pytest.raises(error, match=match):
        football_env.parallel_env(**kwargs)


@pytest.fixture(scope="module")
def env():
    return football_env.parallel_env(time_limit=0.6)


def test_step_before_the_first_reset_says_so():
    with pytest.raises(RuntimeError, match="before reset"):
        football_env.parallel_env().step({})
    with pytest.raises(RuntimeError, match="before reset"):
        gym.make("HumanoidFootball-v0").unwrapped.step(np.zeros(56))


def test_array_instead_of_the_action_dict(env):
    env.reset(seed=0)
    with pytest.raises(TypeError, match=r"actions must be a dict \{agent: action\}"):
        env.step(np.zeros((4, 56)))


def _bad_actions():
    torch = pytest.importorskip("torch")
    return [
        (np.zeros(56, dtype=complex), "complex"),
        (np.array(["0.5"] * 56), "<U3"),
        (np.ma.masked_array(np.zeros(56), mask=np.eye(1, 56, dtype=bool)[0]), "masked"),
        (torch.zeros(56, dtype=torch.bfloat16), "bfloat16"),
        (np.zeros(56, dtype=[("a", "f4")]), "expected real numbers"),
    ]


def test_actions_of_the_wrong_kind_are_rejected_not_coerced():
    for action, match in _bad_actions():
        with pytest.raises(ValueError, match=f"action for 'home_0'.*{match}"):
            check_action("home_0", action, 56)
    torch = pytest.importorskip("torch")
    np.testing.assert_array_equal(check_action("a", torch.full((56,), 2.0), 56), np.ones(56))
    np.testing.assert_array_equal(check_action("a", [0.5] * 56, 56), np.full(56, 0.5))


def test_a_rejected_action_leaves_the_single_agent_view_as_it_was():
    """The other players' random policy draws after the user's action is validated."""
    def rollout(reject_at: int | None):
        env = gym.make("HumanoidFootball-v0", time_limit=0.6)
        env.reset(seed=5)
        observations = []
        for step in range(6):
            if step == reject_at:
                with pytest.raises(ValueError, match="NaN"):
                    env.step(np.full(56, np.nan))
                with pytest.raises(ValueError, match="complex"):
                    env.step(np.zeros(56, dtype=complex))
            observations.append(env.step(np.full(56, 0.3))[0]["opponents"])
        return np.stack(observations)

    np.testing.assert_array_equal(rollout(None), rollout(2))
