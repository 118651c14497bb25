"""Bad input gets clear errors; physics blow-ups end the episode cleanly."""

import pickle

import numpy as np
import pytest

import football_env


@pytest.fixture(scope="module")
def env():
    return football_env.parallel_env(time_limit=2.0)


def _actions(env, **override):
    actions = {a: np.zeros(56) for a in env.possible_agents}
    actions.update(override)
    return actions


def test_nan_action_names_the_agent(env):
    env.reset(seed=0)
    bad = np.zeros(56)
    bad[3] = np.nan
    with pytest.raises(ValueError, match="away_1.*NaN"):
        env.step(_actions(env, away_1=bad))


def test_wrong_shape_names_the_expected_shape(env):
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"home_1.*\(56,\)"):
        env.step(_actions(env, home_1=np.zeros(55)))


def test_unknown_and_missing_agents(env):
    env.reset(seed=0)
    with pytest.raises(ValueError, match="unknown agents"):
        env.step(_actions(env, striker=np.zeros(56)))
    actions = _actions(env)
    del actions["home_0"]
    with pytest.raises(ValueError, match="missing actions.*home_0"):
        env.step(actions)


def test_out_of_range_actions_are_clipped(env):
    env.reset(seed=0)
    env.step(_actions(env, home_0=np.full(56, 7.0)))
    scene = env.game.scene
    np.testing.assert_array_equal(scene.data.ctrl[scene.actuator_ids[0]], 1.0)
    assert env.game.observe()["prev_action"][0].max() == 1.0


def test_step_before_reset_is_an_error():
    fresh = football_env.parallel_env()
    with pytest.raises(RuntimeError, match="reset"):
        fresh.step({})


def test_physics_blow_up_truncates_all_with_flag_and_finite_observations(env):
    env.reset(seed=0)
    data = env.game.scene.data
    data.qvel[:] = 1e12  # an unstable state
    obs, rewards, terms, truncs, infos = env.step(_actions(env))
    assert all(truncs.values())
    assert all(info["physics_unstable"] for info in infos.values())
    for agent_obs in obs.values():
        assert all(np.isfinite(v).all() for v in agent_obs.values())
    assert all(np.isfinite(r) for r in rewards.values())
    assert env.agents == []


def test_pickle_round_trip_mid_episode_continues_identically(env):
    env.reset(seed=5)
    rng = np.random.default_rng(0)
    for _ in range(5):
        env.step({a: rng.uniform(-1, 1, 56) for a in env.agents})
    clone = pickle.loads(pickle.dumps(env))
    actions = [{a: rng.uniform(-1, 1, 56) for a in env.possible_agents} for _ in range(10)]
    for step in actions:
        first, *_ = env.step(step)
        second, *_ = clone.step(step)
    np.testing.assert_array_equal(first["home_0"]["joints_pos"], second["home_0"]["joints_pos"])
    np.testing.assert_array_equal(env.state(), clone.state())
