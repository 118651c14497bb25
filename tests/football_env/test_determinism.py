"""Seeded resets reproduce whole rollouts (PettingZoo's seed test checks one step)."""

import gymnasium as gym
import numpy as np

import football_env


def _rollout(env, seed, steps=60):
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    trace = [obs["home_0"]["ball_ego_position"].copy()]
    states = []
    for _ in range(steps):
        obs, *_ = env.step({a: rng.uniform(-1, 1, 56) for a in env.agents})
        trace.append(obs["away_1"]["joints_pos"].copy())
        states.append(env.state())
    return np.concatenate([np.ravel(t) for t in trace]), np.stack(states)


def test_seeded_rollouts_repeat_exactly_and_seeds_differ():
    env = football_env.parallel_env()
    a_obs, a_states = _rollout(env, 11)
    b_obs, b_states = _rollout(env, 11)
    np.testing.assert_array_equal(a_obs, b_obs)
    np.testing.assert_array_equal(a_states, b_states)
    c_obs, _ = _rollout(env, 12)
    assert not np.array_equal(a_obs[: c_obs.size], c_obs)


def test_two_instances_agree():
    a_obs, _ = _rollout(football_env.parallel_env(), 3, steps=20)
    b_obs, _ = _rollout(football_env.parallel_env(), 3, steps=20)
    np.testing.assert_array_equal(a_obs, b_obs)


def test_gym_view_including_random_opponents_is_deterministic():
    def run():
        env = gym.make("HumanoidFootball-v0")
        env.reset(seed=4)
        env.action_space.seed(4)
        return np.concatenate([np.ravel(env.step(env.action_space.sample())[0]["opponents"])
                               for _ in range(30)])
    np.testing.assert_array_equal(run(), run())


def test_pettingzoo_seed_tests():
    from pettingzoo.test import parallel_seed_test, seed_test

    parallel_seed_test(lambda: football_env.parallel_env(time_limit=0.6), num_cycles=10)
    seed_test(lambda: football_env.env(time_limit=0.6), num_cycles=10)
