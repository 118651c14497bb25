"""Training loop: smoke learning, checkpoint/resume bookkeeping, LSTM + Dict + priors path."""

from __future__ import annotations

import os
import warnings
from pathlib import Path

import numpy as np
import pytest
import torch

from baselines.common.files import TEMPORARY_MARKER
from baselines.mpo import (
    ENV_REWARD,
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
    info = {"reward_closeness": -1.5, "reward_effort": -0.25}
    np.testing.assert_allclose(extract_rewards(3.0, info, CHANNELS), [-1.5, -0.25])
    np.testing.assert_allclose(extract_rewards(3.0, {}, (RewardChannel(),)), [3.0])
    # ENV_REWARD ("reward") is the env's scalar reward, never an info channel named "reward"
    both = (RewardChannel(ENV_REWARD), RewardChannel("closeness"))
    np.testing.assert_allclose(extract_rewards(3.0, {**info, "reward_reward": 7.0}, both),
                               [3.0, -1.5])
    with pytest.raises(KeyError, match="reward_closeness"):
        extract_rewards(3.0, {}, CHANNELS)
    _, reset_info = PointMassEnv().reset(seed=0)
    np.testing.assert_allclose(extract_rewards(0.0, reset_info, CHANNELS), [0.0, 0.0])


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
    kw.setdefault("checkpoint_every", 100)
    return smoke_config(channels=CHANNELS, min_replay_size=90, replay_ratio=40.0,
                        encoder_sizes=(16, 16), policy_head_sizes=(16,),
                        critic_head_sizes=(16, 16), **kw)


def _parameters(trainer: Trainer) -> dict[str, torch.Tensor]:
    state = trainer.learner.state_dict()
    return {f"{net}.{k}": v for net in ("policy", "critic", "target_policy", "target_critic",
                                        "duals") for k, v in state[net].items()}


def test_killed_run_resumes_exactly(tmp_path: Path) -> None:
    """Checkpoints wait for an episode end, so a killed-and-resumed run equals an uninterrupted
    one: same counters, same learner updates, same parameters."""
    torch.set_num_threads(1)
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

    stale = run_dir / f".{CHECKPOINT_NAME}{TEMPORARY_MARKER}abc.pt"
    stale.write_bytes(b"half a checkpoint")
    resumed = Trainer(lambda: PointMassEnv(), _tiny_config(), checkpoint_dir=run_dir)
    assert not stale.exists()  # Cleaned at the start.
    assert resumed.counters.env_steps == 300  # Due at 300, an episode end (episodes of 30).
    assert resumed.counters.learner_steps == updates_due(300, resumed.config) > 0
    assert len(resumed.replay) == resumed.counters.sequences_added
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # An exact checkpoint resumes without a warning.
        resumed.train(600, progress=False)
    assert resumed.counters == full.counters
    assert resumed.learner.num_steps == full.learner.num_steps == updates_due(600, full.config)
    a, b = _parameters(full), _parameters(resumed)
    assert a.keys() == b.keys()
    for name in a:
        torch.testing.assert_close(b[name], a[name], rtol=0, atol=0, msg=name)


def test_mid_episode_checkpoint_warns_on_resume(tmp_path: Path) -> None:
    Trainer(lambda: PointMassEnv(), _tiny_config(), checkpoint_dir=tmp_path).train(
        95, progress=False)  # The final checkpoint of train() is mid-episode.
    with pytest.warns(RuntimeWarning, match="mid-episode"):
        Trainer(lambda: PointMassEnv(), _tiny_config(), checkpoint_dir=tmp_path)


def test_resume_refuses_another_config(tmp_path: Path) -> None:
    Trainer(lambda: PointMassEnv(), _tiny_config(), checkpoint_dir=tmp_path).train(
        60, progress=False)
    with pytest.raises(ValueError, match=r"another configuration \(batch_size: 16 -> 8; "
                                         r"seed: 0 -> 3\)"):
        Trainer(lambda: PointMassEnv(), _tiny_config(seed=3, batch_size=8),
                checkpoint_dir=tmp_path)
    # Evaluation and checkpoint cadence may change; 60 steps ended two whole episodes, so the
    # final checkpoint is exact and resumes without a warning.
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        resumed = Trainer(lambda: PointMassEnv(),
                          _tiny_config(eval_every=50, checkpoint_every=30), checkpoint_dir=tmp_path)
    assert resumed.counters.env_steps == 60


class _RunsCode:
    def __reduce__(self):
        return (Path.touch, (Path(os.environ["MPO_TEST_MARKER"]),))


def test_crafted_checkpoint_does_not_run_code(tmp_path: Path, monkeypatch) -> None:
    """A pickle payload in checkpoint.pt is refused (weights_only load), not executed."""
    marker = tmp_path / "pwned"
    monkeypatch.setenv("MPO_TEST_MARKER", str(marker))
    run_dir = tmp_path / "run"
    run_dir.mkdir()
    torch.save({"format": "x", "payload": _RunsCode()}, run_dir / CHECKPOINT_NAME)
    with pytest.raises(ValueError, match="not a readable MPO checkpoint"):
        Trainer(lambda: PointMassEnv(), _tiny_config(), checkpoint_dir=run_dir)
    assert not marker.exists()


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
