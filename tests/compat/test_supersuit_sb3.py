"""SuperSuit's PettingZoo-to-SB3 vector env and Stable-Baselines3 PPO on football (issue 10).

The documented recipe: ``pettingzoo_env_to_vec_env_v1`` makes every agent one sub-env of a
Markov vector env (parameter sharing), ``concat_vec_envs_v1(..., base_class=
"stable_baselines3")`` batches copies of the match into an SB3 ``VecEnv``. Short matches make
the run cross several episode ends, so the vector env's automatic resets are exercised.
"""

from __future__ import annotations

import numpy as np
import pytest

ss = pytest.importorskip("supersuit", reason="SuperSuit not installed: pip install "
                         "'humanoid-football[supersuit]' to run its integration test")
sb3 = pytest.importorskip("stable_baselines3", reason="stable-baselines3 not installed: pip "
                          "install 'humanoid-football[supersuit]' to run its integration test")

import football_env  # noqa: E402

TIME_LIMIT = 1.5  # s: 50 control steps per match
NUM_MATCHES = 2
N_STEPS = 128  # per sub-env and PPO iteration: 4 agents x 2 matches x 128 = 1024 samples
ITERATIONS = 2


def test_markov_vector_env_and_ppo_learn():
    env = football_env.parallel_env(flatten_observations=True, time_limit=TIME_LIMIT)
    env = ss.pettingzoo_env_to_vec_env_v1(env)
    env = ss.concat_vec_envs_v1(env, NUM_MATCHES, num_cpus=0, base_class="stable_baselines3")
    assert env.num_envs == 4 * NUM_MATCHES
    assert env.observation_space.dtype == np.float32
    model = sb3.PPO("MlpPolicy", env, n_steps=N_STEPS, batch_size=256, n_epochs=2,
                    device="cpu")
    model.learn(total_timesteps=ITERATIONS * N_STEPS * env.num_envs)
    assert model.num_timesteps == ITERATIONS * N_STEPS * env.num_envs

    env.reset()
    dones_seen = 0
    for _ in range(60):  # past one match end: every agent's sub-env resets at once
        actions = np.stack([env.action_space.sample() for _ in range(env.num_envs)])
        _, rewards, dones, infos = env.step(actions)
        assert len(infos) == env.num_envs and np.isfinite(rewards).all()
        dones_seen += int(dones.sum())
    assert dones_seen == env.num_envs
    env.close()


def test_concatenated_copies_play_different_kick_offs():
    """``concat_vec_envs_v1`` clones one env with cloudpickle, and SB3 resets without a seed
    (``PPO(seed=...)`` cannot reach SuperSuit's envs). An env that was never seeded must not
    hand its generator's state to its clones, or every copy replays the same kick-offs and
    pitch sizes: Gymnasium's convention is to draw the seed at the first unseeded reset."""
    env = football_env.parallel_env(walker="boxhead", flatten_observations=True)
    env = ss.pettingzoo_env_to_vec_env_v1(env)
    env = ss.concat_vec_envs_v1(env, NUM_MATCHES, num_cpus=0, base_class="stable_baselines3")
    observations = env.reset()
    first, second = observations[:4], observations[4:]
    assert not np.array_equal(first, second), "both copies of the match kicked off identically"
    env.close()


def test_seeding_through_the_concatenated_vector_env_reproduces_the_kick_offs():
    """README's advice: SuperSuit's SB3 wrapper cannot seed (``reset(seed=...)`` raises
    ``'ConcatVecEnv' object has no attribute 'seed'``); ``env.venv.reset(seed=...)`` once
    seeds every copy, and the unseeded resets SB3 makes (``learn``) continue from it."""

    def make():
        env = football_env.parallel_env(walker="boxhead", team_size=1, time_limit=0.3,
                                        flatten_observations=True)
        env = ss.pettingzoo_env_to_vec_env_v1(env)
        return ss.concat_vec_envs_v1(env, NUM_MATCHES, num_cpus=0,
                                     base_class="stable_baselines3")

    runs = []
    for seed in (3, 3, 4):
        env = make()
        first, _ = env.venv.reset(seed=seed)
        runs.append((first, env.reset()))  # SB3's own, unseeded, reset: the next episodes
        env.close()
    np.testing.assert_array_equal(runs[0][0], runs[1][0])
    np.testing.assert_array_equal(runs[0][1], runs[1][1])
    assert not np.array_equal(runs[0][0], runs[2][0])
