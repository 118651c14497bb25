"""SB3 on the suite's threaded vector envs: the same transitions as SB3's DummyVecEnv of
single envs, and PPO learns on it."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import DummyVecEnv, VecMonitor

import drills  # noqa: F401  (registers the drill ids)
from wrappers import SB3VecEnv

KWARGS = {"time_limit": 0.3}  # 10-step episodes: resets inside the run


def _assert_same_obs(a, b):
    for key in a:
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)


def test_threaded_vector_env_matches_dummy_vec_env():
    ours = SB3VecEnv.make("HumanoidFollow-v0", 3, **KWARGS)
    theirs = DummyVecEnv([lambda: gym.make("HumanoidFollow-v0", **KWARGS)] * 3)
    for venv in (ours, theirs):
        venv.seed(7)
    _assert_same_obs(ours.reset(), theirs.reset())
    rng = np.random.default_rng(0)
    ended = 0
    for _ in range(25):
        actions = rng.uniform(-1, 1, (3, *ours.action_space.shape)).astype(np.float32)
        for venv in (ours, theirs):
            venv.step_async(actions)
        (o1, r1, d1, i1), (o2, r2, d2, i2) = ours.step_wait(), theirs.step_wait()
        _assert_same_obs(o1, o2)
        np.testing.assert_array_equal(r1, r2)
        np.testing.assert_array_equal(d1, d2)
        for a, b in zip(i1, i2, strict=True):
            assert a.keys() >= {k for k in b if k != "episode"}
            assert a.get("TimeLimit.truncated", False) == b.get("TimeLimit.truncated", False)
            assert a["fitness"] == b["fitness"]
            if "terminal_observation" in b:
                _assert_same_obs(a["terminal_observation"], b["terminal_observation"])
                ended += 1
    assert ended >= 6  # every env ended at least twice
    ours.close()


def test_ppo_learns_through_it():
    venv = VecMonitor(SB3VecEnv.make("HumanoidFollow-v0", 2, **KWARGS))
    model = PPO("MultiInputPolicy", venv, n_steps=32, batch_size=32, n_epochs=1, seed=0,
                policy_kwargs={"net_arch": [16]}, device="cpu")
    model.learn(128)
    assert model.num_timesteps == 128 and len(model.ep_info_buffer) >= 10
    venv.close()


def test_other_autoreset_modes_are_refused():
    envs = gym.make_vec("HumanoidFollow-v0", 1, vectorization_mode="vector_entry_point",
                        autoreset_mode=AutoresetMode.NEXT_STEP, **KWARGS)
    with pytest.raises(ValueError, match="SAME_STEP"):
        SB3VecEnv(envs)
    envs.close()


def test_one_v_one_dict_observations_pass_sb3s_time_limit_bootstrap():
    """SB3 turns ``terminal_observation`` into tensors with ``obs_to_tensor`` (each key
    reshaped to ``(-1, *shape)``) to bootstrap at the time limit: a zero-size 1 v 1
    ``teammates`` key failed there (``cannot reshape array of size 0``)."""
    env = gym.make("HumanoidFootball-v0", walker="boxhead", team_size=1, time_limit=0.3)
    model = PPO("MultiInputPolicy", env, n_steps=16, batch_size=16, device="cpu")
    obs, _ = env.reset(seed=0)
    tensors, vectorized = model.policy.obs_to_tensor(obs)
    assert not vectorized and all(t.shape[0] == 1 for t in tensors.values())
    model.learn(total_timesteps=32)  # crosses the 10-step time limit: the bootstrap runs
    env.close()
