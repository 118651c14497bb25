"""Command line: ``python -m baselines.mpo --env Pendulum-v1 --steps 30000 --checkpoint-dir D``.

Re-running with the same ``--checkpoint-dir`` resumes from its last checkpoint. ``--smoke``
runs a tiny fixed-seed configuration for a couple of thousand steps (CI / installation check).
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence

import gymnasium as gym

from baselines.mpo.presets import control_config, smoke_config
from baselines.mpo.train import Trainer


def main(argv: Sequence[str] | None = None, default_env: str = "Pendulum-v1") -> float:
    p = argparse.ArgumentParser(description="Train MPO on a Gymnasium Box-action env.")
    p.add_argument("--env", default=default_env)
    p.add_argument("--steps", type=int, default=30_000)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--lstm", action="store_true", help="LSTM policy/critic with burn-in")
    p.add_argument("--checkpoint-dir", default=None)
    p.add_argument("--checkpoint-every", type=int, default=5_000)
    p.add_argument("--eval-every", type=int, default=2_000)
    p.add_argument("--smoke", action="store_true", help="tiny config, 2000 steps")
    p.add_argument("--no-progress", action="store_true")
    args = p.parse_args(argv)

    recurrent = dict(use_lstm=True, sequence_length=10, sequence_period=5, burn_in=5,
                     lstm_size=128, batch_size=16) if args.lstm else {}
    make = smoke_config if args.smoke else control_config
    steps = 2_000 if args.smoke else args.steps
    cfg = make(seed=args.seed, checkpoint_every=args.checkpoint_every,
               eval_every=0 if args.smoke else args.eval_every, **recurrent)
    trainer = Trainer(lambda: gym.make(args.env), cfg, checkpoint_dir=args.checkpoint_dir)
    before = trainer.evaluate(3) if args.smoke else None
    history = trainer.train(steps, progress=not args.no_progress)
    final = trainer.evaluate(cfg.eval_episodes)
    for s, r in history.evals:
        print(f"eval  steps={s:<8d} return={r:.1f}")
    if before is not None:
        print(f"smoke: initial return {before:.1f}")
    print(f"final return {final:.1f} after {trainer.counters.env_steps} env steps, "
          f"{trainer.counters.learner_steps} learner steps")
    return final
