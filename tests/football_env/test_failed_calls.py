"""A call that fails leaves the env as it was: after a rejected reset, seed or action the
env produces exactly the trajectory of an env that never saw the call."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import drills
import football_env
from football_env.vector import FootballVectorEnv

#: One-versus-one BoxHead on a sampled pitch (so a reset draws the pitch from the generator).
KWARGS = {"walker": "boxhead", "team_size": 1, "time_limit": 3.0, "flatten_observations": True}
NAN = float("nan")


def _actions(rng, env):
    return {a: rng.uniform(-1, 1, env.action_space(a).shape) for a in env.possible_agents}


def _parallel_run(failed_call=None):
    """Observations, rewards and states of reset(seed=0), 4 steps, [the failed call], 4 steps,
    an unseeded reset and 3 steps."""
    env = football_env.parallel_env(**KWARGS)
    rng = np.random.default_rng(7)
    out = []
    obs, _ = env.reset(seed=0)
    out.append(obs)
    for k in range(11):
        if k == 4 and failed_call is not None:
            failed_call(env)
        if k == 8:
            obs, _ = env.reset()
        else:
            obs, rewards, *_ = env.step(_actions(rng, env))
            out.append(rewards)
        out += [obs, env.state()]
    env.close()
    return out


def _same(a, b):
    assert len(a) == len(b)
    for x, y in zip(a, b):
        if isinstance(x, dict):
            assert x.keys() == y.keys()
            for k in x:
                np.testing.assert_array_equal(x[k], y[k])
        else:
            np.testing.assert_array_equal(x, y)


def _raises(error, match, **reset_kwargs):
    def call(env):
        with pytest.raises(error, match=match):
            env.reset(**reset_kwargs)
    return call


PARALLEL_FAILURES = {
    "ball outside the field, seeded": _raises(ValueError, "ball_pos .* must be inside the field",
                                             seed=3, options={"ball_pos": [500, 0]}),
    "ball outside the field": _raises(ValueError, "inside the field",
                                      options={"ball_pos": [500, 0]}),
    "player outside the arena": _raises(ValueError, "player_pos must be inside the arena",
                                        options={"player_pos": [[0, 0], [90, 0]]}),
    "ball NaN": _raises(ValueError, r"options\['ball_pos'\] must be finite",
                        options={"ball_pos": [NAN, 0]}),
    "ball 1e6 m high": _raises(ValueError, r"height must be at most 10\.0 m",
                               options={"ball_pos": [0, 0, 1e6]}),
    "yaw 1e30": _raises(ValueError, r"player_yaw'\] must be radians in \[-2 pi, 2 pi\]",
                        options={"player_yaw": [1e30, 0]}),
    "options not a dict": _raises(TypeError, "options must be a dict", options="x"),
    "seed -1": _raises(ValueError, "seed must be None or a non-negative integer, got -1",
                       seed=-1),
    "seed True": _raises(TypeError, "seed must be None or a non-negative integer, got True",
                         seed=True),
    "seed [1, 2]": _raises(TypeError, r"seed must be None or a non-negative integer, got "
                                      r"\[1, 2\]", seed=[1, 2]),
    "seed 'a'": _raises(TypeError, "seed must be None or a non-negative integer", seed="a"),
    "seed 1.5": _raises(TypeError, "seed must be None or a non-negative integer", seed=1.5),
}


@pytest.fixture(scope="module")
def parallel_reference():
    return _parallel_run()


@pytest.mark.parametrize("case", list(PARALLEL_FAILURES))
def test_parallel_env_goes_on_as_if_a_rejected_reset_never_happened(parallel_reference, case):
    _same(_parallel_run(PARALLEL_FAILURES[case]), parallel_reference)


def _gym_run(env, failed_call=None, steps: int = 11, fail_at: int = 4, reset_at: int = 8):
    """Observations and rewards of a seeded run of a Gymnasium ``env`` that sees
    ``failed_call`` at step ``fail_at`` and a plain reset at ``reset_at``."""
    rng = np.random.default_rng(7)
    obs, _ = env.reset(seed=0)
    out = [obs]
    for k in range(steps):
        if k == fail_at and failed_call is not None:
            failed_call(env)
        if k == reset_at:
            obs, _ = env.reset()
        else:
            obs, reward, *_ = env.step(rng.uniform(-1, 1, env.action_space.shape))
            out.append(reward)
        out.append(obs)
    env.close()
    return out


def _single_run(failed_call=None):
    return _gym_run(gym.make("HumanoidFootball-v0", **KWARGS), failed_call)


@pytest.mark.parametrize("case", ["ball NaN", "ball outside the field, seeded", "seed -1",
                                  "seed True", "yaw 1e30"])
def test_single_agent_env_keeps_its_opponents_after_a_rejected_reset(case):
    """The other players' random policy is not reseeded by a reset that fails."""
    _same(_single_run(PARALLEL_FAILURES[case]), _single_run())


def _aec_run(bad_action=None):
    env = football_env.env(**KWARGS)
    env.reset(seed=0)
    rng = np.random.default_rng(7)
    out = []
    for k in range(10):
        agent = env.agent_selection
        if k == 4 and bad_action is not None:
            with pytest.raises(ValueError, match=f"action for {agent!r}"):
                env.step(bad_action)
        env.step(rng.uniform(-1, 1, env.action_space(agent).shape))
        out.append(env.observe(env.agent_selection))
        out.append(env.rewards[env.agent_selection])
    env.close()
    return out


@pytest.mark.parametrize("bad", [np.full(3, NAN), np.zeros(4), "home", None, [[0.0] * 3]],
                         ids=["nan", "shape", "string", "none", "nested"])
def test_aec_env_rejects_a_bad_action_when_given_and_goes_on(bad):
    _same(_aec_run(bad), _aec_run())


def _drill_run(failed_call=None):
    return _gym_run(drills.ShootEnv(time_limit=3.0), failed_call, steps=8, fail_at=3,
                    reset_at=6)


@pytest.mark.parametrize("kwargs, error, match", [
    ({"options": {"ball_pos": [NAN, 0]}}, ValueError, r"ShootEnv takes no reset options .*"
                                                      r"\['ball_pos'\]"),
    ({"options": "x"}, TypeError, "options must be None or an empty dict"),
    ({"seed": -1}, ValueError, "seed must be None or a non-negative integer"),
    ({"seed": True}, TypeError, "seed must be None or a non-negative integer"),
])
def test_drills_reject_reset_options_and_bad_seeds_without_changing(kwargs, error, match):
    _same(_drill_run(_raises(error, match, **kwargs)), _drill_run())


def test_drills_accept_empty_options():
    env = drills.ShootEnv(time_limit=3.0)
    a, _ = env.reset(seed=1, options={})
    b, _ = env.reset(seed=1, options=None)
    _same([a], [b])


def _vector_run(failed_call=None):
    envs = FootballVectorEnv(2, num_threads=1, **KWARGS)
    rng = np.random.default_rng(7)
    obs, _ = envs.reset(seed=0)
    out = [obs]
    for k in range(6):
        if k == 3 and failed_call is not None:
            failed_call(envs)
        obs, rewards, *_ = envs.step(rng.uniform(-1, 1, envs.action_space.shape))
        out += [obs, rewards]
    envs.close()
    return out


@pytest.mark.parametrize("kwargs, error, match", [
    ({"seed": 5, "options": {"ball_pos": [500, 0]}}, ValueError, "inside the field"),
    ({"seed": "a"}, TypeError, r"seed must be None, a non-negative integer or a list of 2 of "
                               r"them, got 'a'"),
    ({"seed": [1, "b"]}, TypeError, r"seed\[1\] must be None or a non-negative integer"),
    ({"seed": [True, 2]}, TypeError, r"seed\[0\] must be"),
    ({"seed": -1}, ValueError, "seed must be None or a non-negative integer, got -1"),
    ({"seed": [1, 2, 3]}, ValueError, "got a list of 3"),
])
def test_vector_env_goes_on_as_if_a_rejected_reset_never_happened(kwargs, error, match):
    _same(_vector_run(_raises(error, match, **kwargs)), _vector_run())
