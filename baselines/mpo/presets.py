"""Named configurations. ``MPOConfig()`` itself carries the Acme / paper defaults; these presets
only change what small single-machine benchmarks need."""

from __future__ import annotations

from typing import Any

from baselines.mpo.config import MPOConfig


def control_config(**overrides: Any) -> MPOConfig:
    """Feed-forward MPO for Gymnasium control tasks (Pendulum, MuJoCo) on a few CPU cores.

    Differences from Acme's defaults: no LSTM, short sequences (5-step Retrace), small batch
    with one update per env step (replay_ratio = batch_size * sequence_length), larger learning
    rates, faster target updates and a looser mean trust region so that the policy can move
    within ~10^4 environment steps.
    """
    kw: dict[str, Any] = dict(
        use_lstm=False,
        sequence_length=5,
        sequence_period=4,
        batch_size=32,
        replay_ratio=160.0,
        min_replay_size=1_000,
        policy_lr=3e-4,
        critic_lr=3e-4,
        target_update_period=20,
        epsilon_mean=1e-2,
        epsilon_stddev=1e-4,
        eval_every=2_000,
        eval_episodes=5,
    )
    kw.update(overrides)
    return MPOConfig(**kw)


def smoke_config(**overrides: Any) -> MPOConfig:
    """Tiny networks and budget for CI smoke tests (fixed seed)."""
    kw: dict[str, Any] = dict(
        encoder_sizes=(64, 64),
        policy_head_sizes=(64,),
        critic_head_sizes=(64, 64),
        init_temperature=1.0,
        lstm_size=64,
        batch_size=16,
        replay_ratio=80.0,
        min_replay_size=300,
        num_samples=10,
        eval_every=0,
        checkpoint_every=0,
    )
    kw.update(overrides)
    return control_config(**kw)
