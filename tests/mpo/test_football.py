"""The MPO networks and training loop on the real football env."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import torch

import football_env
from baselines.mpo import Actor, Trainer
from baselines.mpo.football import FOOTBALL_CHANNELS, football_observation_spec
from baselines.mpo.networks import PolicyNetwork, obs_to_torch
from baselines.mpo.presets import smoke_config


def _football_obs(seed: int = 0):
    env = football_env.parallel_env()
    observations, _ = env.reset(seed=seed)
    batch = {k: np.stack([observations[a][k] for a in env.agents])
             for k in observations["home_0"]}
    return env, batch


def test_attention_network_on_real_football_observations_is_order_invariant():
    env, batch = _football_obs()
    space = env.observation_space("home_0")
    config = smoke_config(observation_spec=football_observation_spec(space), use_lstm=True)
    policy = PolicyNetwork(space, 56, config)
    obs = {k: v[None] for k, v in obs_to_torch(batch).items()}  # [T=1, B=4, ...]
    mean, std, _ = policy(obs, policy.initial_state(4))
    assert mean.shape == (1, 4, 56) and torch.all(std > 0)
    swapped = dict(obs)
    swapped["opponents"] = obs["opponents"].flip(-2)
    mean_swapped, _, _ = policy(swapped, policy.initial_state(4))
    torch.testing.assert_close(mean, mean_swapped, rtol=1e-5, atol=1e-6)


def test_actor_acts_for_all_four_players_in_one_batch():
    env, batch = _football_obs(1)
    space = env.observation_space("home_0")
    actor = Actor(space, env.action_space("home_0"),
                  smoke_config(observation_spec=football_observation_spec(space)))
    out = actor.act(batch, actor.initial_state(4))
    assert out.env_action.shape == (4, 56) and np.all(np.abs(out.env_action) <= 1)
    env.step(dict(zip(env.agents, out.env_action)))


def test_trainer_runs_on_the_gymnasium_football_view_with_its_reward_channels():
    torch.set_num_threads(1)

    def make():
        return gym.make("HumanoidFootball-v0", time_limit=1.5)

    space = make().observation_space
    config = smoke_config(observation_spec=football_observation_spec(space),
                          channels=FOOTBALL_CHANNELS, min_replay_size=60, replay_ratio=16.0,
                          seed=0)
    trainer = Trainer(make, config)
    trainer.train(150, progress=False)
    assert trainer.counters.learner_steps > 0
    assert np.isfinite(trainer.evaluate(1))
