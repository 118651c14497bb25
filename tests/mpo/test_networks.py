"""Football torso on a synthetic Dict space: shapes, order invariance, LSTM paths."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import torch

from baselines.mpo import MPOConfig, ObservationSpec, RewardChannel
from baselines.mpo.networks import CriticNetwork, PolicyNetwork

TEAM = 2
FEAT = 5


def football_space() -> gym.spaces.Dict:
    box = lambda *s: gym.spaces.Box(-np.inf, np.inf, s, np.float32)  # noqa: E731
    return gym.spaces.Dict({
        "joints_pos": box(7), "joints_vel": box(7), "body_height": box(1),
        "ball_ego_position": box(3), "left_goal": box(2, 2), "corners": box(4, 2),
        "teammates": box(TEAM - 1, FEAT), "opponents": box(TEAM, FEAT), "unused": box(3),
    })


def football_config(**kw) -> MPOConfig:
    spec = ObservationSpec(
        proprio=("joints_pos", "joints_vel", "body_height"),
        context=("ball_ego_position", "left_goal", "corners"),
        teammates="teammates", opponents="opponents",
    )
    return MPOConfig(observation_spec=spec, encoder_sizes=(32, 32), player_encoder_sizes=(16, 16),
                     attention_dim=8, lstm_size=32, policy_head_sizes=(32,),
                     critic_head_sizes=(32,),
                     channels=(RewardChannel("scoring", 1.0, 0.99),
                               RewardChannel("vel_to_ball", 0.1, 0.9)), **kw)


def sample_obs(space: gym.spaces.Dict, lead: tuple[int, ...], seed: int = 0) -> dict:
    g = torch.Generator().manual_seed(seed)
    return {k: torch.randn(*lead, *s.shape, generator=g) for k, s in space.spaces.items()}


def test_football_policy_and_critic_shapes() -> None:
    space, cfg = football_space(), football_config()
    policy, critic = PolicyNetwork(space, 4, cfg), CriticNetwork(space, 4, cfg)
    assert policy.torso.encoder.attention.num_heads == 6
    obs = sample_obs(space, (5, 3))  # [T, B]
    mean, std, state = policy(obs, policy.initial_state(3))
    assert mean.shape == std.shape == (5, 3, 4) and torch.all(std > 0)
    assert state[0].shape == (3, 32)
    emb, _ = critic.embed(obs, critic.initial_state(3))
    q = critic.q(emb, torch.randn(7, 5, 3, 4))  # 7 action samples share one unroll.
    assert q.shape == (7, 5, 3, 2)


def test_football_torso_is_invariant_to_player_order() -> None:
    space, cfg = football_space(), football_config(use_lstm=False)
    policy, critic = PolicyNetwork(space, 4, cfg), CriticNetwork(space, 4, cfg)
    obs = sample_obs(space, (1, 6), seed=1)
    perm = dict(obs)
    perm["opponents"] = obs["opponents"].flip(-2)
    perm["teammates"] = obs["teammates"].flip(-2)
    m1, s1, _ = policy(obs, ())
    m2, s2, _ = policy(perm, ())
    torch.testing.assert_close(m1, m2)
    torch.testing.assert_close(s1, s2)
    a = torch.randn(1, 6, 4)
    torch.testing.assert_close(critic.q(critic.embed(obs, ())[0], a),
                               critic.q(critic.embed(perm, ())[0], a))
    # Swapping a teammate with an opponent is *not* a symmetry: roles have their own encoders.
    swapped = dict(obs)
    swapped["teammates"] = obs["opponents"][..., :1, :]
    swapped["opponents"] = torch.cat([obs["teammates"], obs["opponents"][..., 1:, :]], dim=-2)
    assert not torch.allclose(policy(swapped, ())[0], m1)
    # Keys outside the spec are ignored.
    noisy = dict(obs)
    noisy["unused"] = obs["unused"] + 100.0
    torch.testing.assert_close(policy(noisy, ())[0], m1)


def test_lstm_unroll_equals_stepwise() -> None:
    space, cfg = football_space(), football_config()
    policy = PolicyNetwork(space, 4, cfg)
    obs = sample_obs(space, (4, 2), seed=2)
    full, _, _ = policy(obs, policy.initial_state(2))
    state, steps = policy.initial_state(2), []
    for t in range(4):
        m, _, state = policy({k: v[t : t + 1] for k, v in obs.items()}, state)
        steps.append(m)
    torch.testing.assert_close(torch.cat(steps), full)
