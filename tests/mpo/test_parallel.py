"""Actor and learner in parallel (baselines.mpo.parallel): the replay ratio is held, state
comes back for checkpoints, errors and interrupts leave no learner process behind."""

from __future__ import annotations

import multiprocessing
from pathlib import Path

import numpy as np
import pytest
import torch

from baselines.mpo import RewardChannel, Trainer, updates_due
from baselines.mpo.parallel import LearnerProcess, to_bytes, tolerance_updates
from baselines.mpo.presets import smoke_config
from baselines.mpo.toy_envs import PointMassEnv
from baselines.mpo.train import CHECKPOINT_NAME

CHANNELS = (RewardChannel("closeness", alpha=1.0, gamma=0.9),
            RewardChannel("effort", alpha=1.0, gamma=0.5))


def _config(**kw):
    kw = {"checkpoint_every": 100, "parallel": True, **kw}
    return smoke_config(channels=CHANNELS, min_replay_size=90, replay_ratio=40.0,
                        encoder_sizes=(16, 16), policy_head_sizes=(16,),
                        critic_head_sizes=(16, 16), weights_period=3, **kw)


def _no_learner_processes() -> bool:
    return not [p for p in multiprocessing.active_children() if p.name == "mpo-learner"]


def test_parallel_training_holds_the_replay_ratio_and_returns_the_state() -> None:
    trainer = Trainer(lambda: PointMassEnv(), _config(checkpoint_every=0))
    initial = {k: v.clone() for k, v in trainer.learner.policy.state_dict().items()}
    seen: list[tuple[int, int]] = []
    trainer.train(300, progress=False,
                  callback=lambda t: seen.append((t.counters.env_steps,
                                                  t.counters.learner_steps)))
    assert _no_learner_processes()
    cfg = trainer.config
    # The learner never runs ahead of the ratio and the actor never gets further ahead than
    # the tolerance; at the end every owed update has been made.
    tolerance = tolerance_updates(cfg)
    assert all(due - tolerance <= done <= due
               for due, done in ((updates_due(s, cfg), u) for s, u in seen))
    assert trainer.counters.learner_steps == trainer.learner.num_steps == updates_due(300, cfg)
    assert len(trainer.replay) == trainer.counters.sequences_added > 0
    # The learner's networks came back and the actor acts with them.
    policy = trainer.learner.policy.state_dict()
    assert any(not torch.equal(policy[k], initial[k]) for k in policy)
    for k, v in trainer.actor.policy.state_dict().items():
        torch.testing.assert_close(v, policy[k], rtol=0, atol=0)


def test_parallel_run_interrupted_resumes_from_its_checkpoint(tmp_path: Path) -> None:
    def kill(trainer: Trainer) -> None:
        if trainer.counters.env_steps == 250:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        Trainer(lambda: PointMassEnv(), _config(), checkpoint_dir=tmp_path).train(
            360, progress=False, callback=kill)
    assert _no_learner_processes()
    assert [p.name for p in tmp_path.iterdir()] == [CHECKPOINT_NAME]
    resumed = Trainer(lambda: PointMassEnv(), _config(), checkpoint_dir=tmp_path)
    assert resumed.counters.env_steps == 210  # Due at 200, written at the episode end.
    assert len(resumed.replay) == resumed.counters.sequences_added
    assert 0 < resumed.counters.learner_steps <= updates_due(210, resumed.config)
    resumed.train(360, progress=False)
    assert resumed.counters.learner_steps == updates_due(360, resumed.config)
    assert len(resumed.replay) == resumed.counters.sequences_added
    # The synchronous loop resumes the same checkpoint (parallel is a resumable change).
    sync = Trainer(lambda: PointMassEnv(), _config(parallel=False), checkpoint_dir=tmp_path)
    assert sync.counters == resumed.counters


def test_learner_process_error_is_raised_in_the_training_loop() -> None:
    env = PointMassEnv()
    trainer = Trainer(lambda: env, _config(checkpoint_every=0))
    remote = LearnerProcess(env.observation_space, env.action_space, trainer.config, [],
                            to_bytes(trainer._learner_state()))
    try:
        bad = {"obs": np.zeros((3, 3), np.float32)}  # Not a replay sequence of this config.
        remote.insert([bad, {"obs": np.zeros((5,), np.float32)}], env_steps=10_000)
        with pytest.raises(RuntimeError, match="learner process failed"):
            remote.wait_for(1)
    finally:
        remote.close()
    assert not remote.process.is_alive()


class _Inbox:
    def __init__(self) -> None:
        self.messages: list[tuple] = []

    def put(self, message: tuple) -> None:
        self.messages.append(message)


def test_inserts_travel_with_the_sequences_not_every_env_step() -> None:
    # One message per step that brings a sequence, carrying the latest env step count; steps
    # without one are sent only before the training loop waits or pulls (LearnerProcess._flush).
    remote = object.__new__(LearnerProcess)
    remote._inbox, remote._pending = _Inbox(), []
    remote._env_steps = remote._sent_steps = 100
    seq = {"obs": np.zeros((6, 2), np.float32)}
    for step in range(101, 109):
        remote.insert([seq] if step % 4 == 0 else [], step)
    assert [(m[0], len(m[1]), m[2]) for m in remote._inbox.messages] == [
        ("insert", 1, 104), ("insert", 1, 108)]
    remote.insert([], 109)
    remote._flush()
    remote._flush()  # Nothing new: nothing sent.
    assert [(len(m[1]), m[2]) for m in remote._inbox.messages[2:]] == [(0, 109)]


def test_learner_process_starts_with_passive_openmp_unless_set(monkeypatch) -> None:
    import os

    from baselines.mpo.parallel import passive_openmp

    monkeypatch.delenv("OMP_WAIT_POLICY", raising=False)
    with passive_openmp():
        assert os.environ["OMP_WAIT_POLICY"] == "PASSIVE"
    assert "OMP_WAIT_POLICY" not in os.environ
    monkeypatch.setenv("OMP_WAIT_POLICY", "ACTIVE")
    with passive_openmp():
        assert os.environ["OMP_WAIT_POLICY"] == "ACTIVE"
    assert os.environ["OMP_WAIT_POLICY"] == "ACTIVE"
