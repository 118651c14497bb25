"""Training loop: smoke learning, checkpoint/resume bookkeeping, LSTM + Dict + priors path."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch

from baselines.mpo import (
    Actor,
    Learner,
    ObservationSpec,
    RewardChannel,
    Trainer,
    extract_rewards,
    updates_due,
)
from baselines.mpo.presets import smoke_config
from baselines.mpo.toy_envs import PointMassEnv
from baselines.mpo.train import CHECKPOINT_NAME

CHANNELS = (RewardChannel("closeness", alpha=1.0, gamma=0.9),
            RewardChannel("effort", alpha=1.0, gamma=0.5))


def test_extract_rewards() -> None:
    info = {"reward_channels": {"closeness": -1.5, "effort": -0.25}}
    np.testing.assert_allclose(extract_rewards(3.0, info, CHANNELS), [-1.5, -0.25])
    np.testing.assert_allclose(extract_rewards(3.0, {}, (RewardChannel(),)), [3.0])
    with pytest.raises(KeyError):
        extract_rewards(3.0, {}, CHANNELS)


def test_actor_is_batched_bounded_and_resettable() -> None:
    env = PointMassEnv()
    actor = Actor(env.observation_space, env.action_space, smoke_config(use_lstm=True))
    obs = np.stack([env.reset(seed=i)[0] for i in range(5)])
    state = actor.initial_state(5)
    out = actor.act(obs * 50.0, state)
    assert out.action.shape == (5, 2) and out.log_prob.shape == (5,)
    assert np.all(np.abs(out.env_action) <= 1.0)
    state = Actor.reset_state(out.state, np.array([True, False, False, False, True]))
    assert torch.all(state[0][[0, 4]] == 0) and torch.any(state[0][1] != 0)
    det = actor.act(obs, state, deterministic=True)
    det2 = actor.act(obs, state, deterministic=True)
    np.testing.assert_array_equal(det.action, det2.action)


def test_smoke_learns_point_mass() -> None:
    """CI smoke test: fixed seed, multi-channel rewards, clear improvement over the start."""
    torch.set_num_threads(1)
    trainer = Trainer(lambda: PointMassEnv(), smoke_config(channels=CHANNELS, seed=0))
    before = trainer.evaluate(10)
    trainer.train(2_500, progress=False)
    after = trainer.evaluate(10)
    assert after > before + 10.0, (before, after)
    assert trainer.counters.learner_steps == updates_due(2_500, trainer.config)


def _tiny_config(**kw):
    return smoke_config(channels=CHANNELS, min_replay_size=90, replay_ratio=40.0,
                        encoder_sizes=(16, 16), policy_head_sizes=(16,),
                        critic_head_sizes=(16, 16), checkpoint_every=100, **kw)


def test_killed_run_resumes_with_same_bookkeeping(tmp_path: Path) -> None:
    full = Trainer(lambda: PointMassEnv(), _tiny_config(), checkpoint_dir=tmp_path / "a")
    full.train(600, progress=False)

    def kill(trainer: Trainer) -> None:
        if trainer.counters.env_steps == 350:
            raise KeyboardInterrupt

    run_dir = tmp_path / "b"
    with pytest.raises(KeyboardInterrupt):
        Trainer(lambda: PointMassEnv(), _tiny_config(), checkpoint_dir=run_dir).train(
            600, progress=False, callback=kill)
    assert [p.name for p in run_dir.iterdir()] == [CHECKPOINT_NAME]  # No temp files left.

    resumed = Trainer(lambda: PointMassEnv(), _tiny_config(), checkpoint_dir=run_dir)
    assert resumed.counters.env_steps == 300
    assert resumed.counters.learner_steps == updates_due(300, resumed.config) > 0
    assert len(resumed.replay) == resumed.counters.sequences_added
    resumed.train(600, progress=False)
    assert resumed.counters == full.counters
    assert resumed.learner.num_steps == full.learner.num_steps == updates_due(600, full.config)


def test_recurrent_dict_learner_with_mixture_prior() -> None:
    """LSTM + burn-in on Dict observations; lambda * KL(pi || mixture prior) is optimised."""
    torch.manual_seed(0)
    spec = ObservationSpec(proprio=("position",), context=("goal",))
    cfg = _tiny_config(use_lstm=True, lstm_size=16, sequence_length=4, sequence_period=2,
                       burn_in=2, observation_spec=spec, prior_kl_lambda=10.0,
                       prior_weights=(3.0, 1.0), init_alpha_mean=1e-3, init_alpha_stddev=1e-3,
                       policy_lr=1e-3)
    trainer = Trainer(lambda: PointMassEnv(dict_obs=True), cfg)
    trainer.train(300, progress=False)
    batch = trainer.replay.sample(16, np.random.default_rng(0))
    assert batch["obs/position"].shape == (16, cfg.stored_length, 2)
    assert batch["state_0"].shape == (16, 16)

    def prior(mean: float):
        def fn(obs: dict[str, torch.Tensor]) -> tuple[torch.Tensor, torch.Tensor]:
            shape = (*obs["goal"].shape[:-1], 2)
            return torch.full(shape, mean), torch.full(shape, 0.2)
        return fn

    env = PointMassEnv(dict_obs=True)
    learner = Learner(env.observation_space, env.action_space, cfg,
                      priors=[prior(0.5), prior(-0.5)])
    kls = [learner.step(batch)["prior_kl"] for _ in range(40)]
    assert all(np.isfinite(kls))
    assert kls[-1] < 0.5 * kls[0]
