"""The trainer steps its envs through one Gymnasium vector env; the suite's ids use the
threaded vector entry point, with the same trajectories as single envs."""

import gymnasium as gym
import numpy as np
import pytest
import torch

import drills  # noqa: F401  (registers the drill ids)
from baselines.mpo import Trainer
from baselines.mpo.presets import smoke_config
from drills.vector import DrillVectorEnv


def _config(**overrides):
    return smoke_config(num_envs=2, min_replay_size=30, batch_size=4, replay_ratio=4.0,
                        eval_every=0, encoder_sizes=(16, 16), policy_head_sizes=(16,),
                        critic_head_sizes=(16, 16), num_samples=4, seed=3, **overrides)


def test_threaded_and_sync_vector_envs_give_the_same_run():
    kwargs = {"time_limit": 0.3}  # 10 steps: several episodes and masked resets per env
    threaded = Trainer("HumanoidFollow-v0", _config(), env_kwargs=kwargs)
    sync = Trainer(lambda: gym.make("HumanoidFollow-v0", **kwargs), _config())
    assert isinstance(threaded.envs.unwrapped, DrillVectorEnv)
    assert isinstance(sync.envs, gym.vector.SyncVectorEnv)
    for trainer in (threaded, sync):
        torch.manual_seed(0)  # the learner samples from torch's global generator
        trainer.train(100, progress=False)
    assert threaded.counters.episodes == sync.counters.episodes >= 8
    assert threaded.history.train_returns == sync.history.train_returns
    for key, value in threaded.replay.sample(16, np.random.default_rng(0)).items():
        np.testing.assert_array_equal(value, sync.replay.sample(16, np.random.default_rng(0))[key])
    threaded.close()
    sync.close()


def test_env_kwargs_need_an_id():
    with pytest.raises(ValueError, match="env_kwargs go with an env id"):
        Trainer(lambda: gym.make("HumanoidFollow-v0"), _config(), env_kwargs={"time_limit": 1})
