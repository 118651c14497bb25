"""MPO in an unbounded (Gaussian latent) action space: no clipping, no penalty, N(0, I) scale."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest
import torch

from baselines.mpo import ActionScaler, Actor, MPOConfig, RewardChannel, Trainer
from baselines.mpo.actor import is_bounded
from baselines.mpo.losses import DualVariables, mpo_policy_loss
from baselines.mpo.networks import CriticNetwork, PolicyNetwork
from baselines.mpo.presets import smoke_config

UNBOUNDED = gym.spaces.Box(-np.inf, np.inf, (3,), np.float32)
BOUNDED = gym.spaces.Box(-1.0, 1.0, (3,), np.float32)
OBS = gym.spaces.Box(-1.0, 1.0, (2,), np.float32)


class FarTargetEnv(gym.Env):
    """Reward -|a - target|^2 with the target (1.8, -1.5) outside [-1, 1]: only an unclipped
    Gaussian policy can reach it."""

    target = np.array([1.8, -1.5], np.float32)

    def __init__(self) -> None:
        self.observation_space = OBS
        self.action_space = gym.spaces.Box(-np.inf, np.inf, (2,), np.float32)

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[Any, dict]:
        super().reset(seed=seed)
        self._t = 0
        return np.zeros(2, np.float32), {}

    def step(self, action: np.ndarray) -> tuple[Any, float, bool, bool, dict]:
        self._t += 1
        reward = -float(np.sum((np.asarray(action) - self.target) ** 2))
        return np.zeros(2, np.float32), reward, False, self._t >= 10, {}


def test_bounds_are_classified() -> None:
    assert is_bounded(BOUNDED) and not is_bounded(UNBOUNDED)
    with pytest.raises(ValueError, match="every action bound"):
        is_bounded(gym.spaces.Box(np.array([-1.0, -np.inf]), np.array([1.0, np.inf])))
    with pytest.raises(TypeError, match="Box"):
        is_bounded(gym.spaces.Discrete(3))


def test_unbounded_actions_reach_env_and_critic_unchanged() -> None:
    a = np.array([[3.0, -2.5, 0.5]], np.float32)
    np.testing.assert_array_equal(ActionScaler(UNBOUNDED).to_env(a), a)
    assert np.abs(ActionScaler(BOUNDED).to_env(a)).max() == 1.0
    cfg = MPOConfig(use_lstm=False, encoder_sizes=(8,), critic_head_sizes=(8,))
    emb = torch.randn(4, 8)
    big, bigger = torch.full((4, 3), 2.0), torch.full((4, 3), 3.0)
    free = CriticNetwork(OBS, 3, cfg, bounded=False)
    clipped = CriticNetwork(OBS, 3, cfg, bounded=True)
    clipped.load_state_dict(free.state_dict())
    assert not torch.allclose(free.q(emb, big), free.q(emb, bigger))
    assert torch.allclose(clipped.q(emb, big), clipped.q(emb, bigger))


def test_initial_stddev_follows_the_action_space() -> None:
    """The std head is softplus(x) * init / softplus(0): same weights, stddev scales with init."""
    obs = torch.zeros(1, 1, 2)

    def std(init: float | None, bounded: bool) -> torch.Tensor:
        torch.manual_seed(0)
        cfg = MPOConfig(init_stddev=init, use_lstm=False, encoder_sizes=(8,),
                        policy_head_sizes=(8,), min_stddev=0.0)
        return PolicyNetwork(OBS, 3, cfg, bounded=bounded)(obs, ())[1]

    ref = std(1.0, True)
    assert torch.allclose(std(None, False), ref)  # Latent default: the prior's unit scale.
    assert torch.allclose(std(None, True), 0.7 * ref)  # Acme's init_scale for [-1, 1].
    assert torch.allclose(std(0.3, False), 0.3 * ref)
    with pytest.raises(ValueError, match="init_stddev"):
        MPOConfig(init_stddev=0.0)


def test_no_penalty_objective_for_unbounded_actions() -> None:
    torch.manual_seed(0)
    mean, std = torch.zeros(4, 3), torch.ones(4, 3)
    actions = 3.0 * torch.randn(8, 4, 3)  # Mostly outside [-1, 1].
    q = torch.randn(8, 4)
    losses = {}
    for bounded in (True, False):
        for penalise in (True, False):
            cfg = MPOConfig(action_penalization=penalise)
            out = mpo_policy_loss(mean, std, mean, std, actions, q, DualVariables(3, cfg), cfg,
                                  bounded=bounded)
            losses[bounded, penalise] = out.loss.item()
    assert losses[True, True] != pytest.approx(losses[True, False])
    assert losses[False, True] == pytest.approx(losses[False, False])


def test_learns_a_target_outside_the_unit_box() -> None:
    """Before unbounded support the actor refused this env; clipping would cap a at +-1."""
    torch.set_num_threads(1)
    cfg = smoke_config(seed=0, channels=(RewardChannel(gamma=0.0),), min_replay_size=200,
                       replay_ratio=40.0, policy_lr=1e-3, critic_lr=1e-3, epsilon_mean=0.05,
                       target_update_period=10, init_alpha_mean=1.0)
    trainer = Trainer(FarTargetEnv, cfg)
    assert not trainer.learner.bounded
    trainer.train(600, progress=False)
    out = trainer.actor.act(np.zeros((1, 2), np.float32), (), deterministic=True)
    np.testing.assert_array_equal(out.env_action, out.action)
    # The mean left the unit box towards the target (sign-correct on both axes, |a| > 1.2).
    assert np.all(out.action[0] * np.sign(FarTargetEnv.target) > 1.2), out.action


def test_trains_through_the_npmp_latent_wrapper(tmp_path) -> None:
    """MPO acts in the 60-d latent of NPMPLatentAction over a drill (tiny random decoder)."""
    import drills
    from tests.npmp_helpers import make_drill_decoder
    from wrappers import NPMPLatentAction

    decoder = make_drill_decoder(tmp_path)

    def make() -> gym.Env:
        return NPMPLatentAction(gym.make("HumanoidFollow-v0", time_limit=0.6), decoder)

    cfg = smoke_config(min_replay_size=40, batch_size=4, replay_ratio=20.0, eval_every=0,
                       encoder_sizes=(16, 16), policy_head_sizes=(16,),
                       critic_head_sizes=(16, 16), num_samples=4)
    trainer = Trainer(make, cfg)
    assert trainer.envs.single_action_space.shape == (60,) and not trainer.learner.bounded
    trainer.train(80, progress=False)
    assert trainer.counters.learner_steps > 0
    actions = trainer.replay.sample(8, np.random.default_rng(0))["action"]
    assert np.abs(actions).max() > 1.5  # Latent samples ~ N(0, I) are stored unclipped.
    assert np.isfinite(trainer.last_stats["critic_loss"])
    assert drills.DRILLS  # The drill ids are registered by the import.
    out = Actor(trainer.envs.single_observation_space, trainer.envs.single_action_space, cfg).act(
        {k: v[None] for k, v in trainer.eval_env.reset(seed=0)[0].items()}, ())
    assert out.env_action.shape == (1, 60)
