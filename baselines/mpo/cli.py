"""Command line: ``python -m baselines.mpo --env Pendulum-v1 --steps 30000``.

Trains MPO on a Gymnasium Box-action env and saves into ``--checkpoint-dir`` (default
``runs/mpo/ENV-seedSEED``): ``checkpoint.pt`` (resumable: re-running with the same directory
continues from it) and, when ``baselines.policy`` is available, the trained policy as
``policy.json`` + ``policy.safetensors`` (runs in NumPy: ``baselines.policy.load_policy``).
``--smoke`` runs a tiny fixed-seed configuration for a couple of thousand steps (CI /
installation check). ``--replay-ratio`` sets how much is learned per env step and
``--loop parallel`` runs the learner in its own process. Needs the train extra (torch).
"""

from __future__ import annotations

import argparse
import importlib.util
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from football_env.cli import DefaultsHelpFormatter


def add_replay_arguments(p: argparse.ArgumentParser, whose: str = "") -> None:
    """``--replay-ratio`` and ``--loop``, for every command that trains with MPO (``whose``:
    e.g. "experts' " when the command trains several learners)."""
    p.add_argument("--replay-ratio", type=float, default=None,
                   help=f"{whose}sampled transitions per env step (MPOConfig.replay_ratio, "
                        "Acme's samples_per_insert in transitions; the presets' batch 32 x 5 "
                        "steps = 160 is one update per env step; Acme MPO's default is 32). "
                        "Default: the preset's (160)")
    p.add_argument("--loop", choices=("sync", "parallel"), default="sync",
                   help="sync: acting and learning in turn in one process (exact, seeded); "
                        "parallel: the learner in its own process (baselines.mpo.parallel), "
                        "which pays where acting costs about as much as learning (low replay "
                        "ratio, free cores)")
    p.add_argument("--learner-threads", type=int, default=None,
                   help="torch threads for learning (MPOConfig.learner_threads). Default: "
                        "half the cores in the sync loop, all but one in the learner process, "
                        "at most 4 (one on 2 cores: on a shared machine more threads spin and "
                        "wait; on 2 idle cores 2 threads learn faster in the sync loop)")


def replay_overrides(args: argparse.Namespace) -> dict[str, Any]:
    """The MPOConfig fields that :func:`add_replay_arguments`' options set."""
    kw: dict[str, Any] = {"parallel": args.loop == "parallel"}
    if args.replay_ratio is not None:
        kw["replay_ratio"] = args.replay_ratio
    if args.learner_threads is not None:
        if args.learner_threads < 1:
            raise ValueError(f"--learner-threads must be at least 1, got {args.learner_threads}")
        kw["learner_threads"] = args.learner_threads
    return kw


def _parser(default_env: str) -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m baselines.mpo", description=__doc__,
                                formatter_class=DefaultsHelpFormatter)
    p.add_argument("--env", default=default_env, help="Gymnasium env id (Box actions)")
    p.add_argument("--steps", type=int, default=30_000, help="environment steps to train for")
    p.add_argument("--seed", type=int, default=0, help="seed of networks, replay and envs")
    p.add_argument("--num-envs", type=int, default=1,
                   help="envs acting in lock-step in one vector env (this suite's ids step "
                        "them in native threads)")
    add_replay_arguments(p)
    p.add_argument("--lstm", action="store_true",
                   help="LSTM policy and critic trained on sequences with burn-in")
    p.add_argument("--checkpoint-dir", default=None,
                   help="where checkpoint and policy go (default runs/mpo/ENV-seedSEED); "
                        "an existing checkpoint there is resumed")
    p.add_argument("--checkpoint-every", type=int, default=5_000,
                   help="environment steps between checkpoints")
    p.add_argument("--eval-every", type=int, default=2_000,
                   help="environment steps between evaluations (0: none)")
    p.add_argument("--smoke", action="store_true",
                   help="tiny fixed-seed configuration, 2000 steps (installation check)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    return p


def default_checkpoint_dir(env_id: str, seed: int) -> Path:
    """``runs/mpo/ENV-seedSEED`` (env ids may contain '/', as in 'ale/Pong-v5')."""
    return Path("runs") / "mpo" / f"{env_id.replace('/', '_')}-seed{seed}"


def main(argv: Sequence[str] | None = None, default_env: str = "Pendulum-v1") -> float:
    args = _parser(default_env).parse_args(argv)
    from baselines.common.extras import require

    require("torch", "to train MPO")
    from baselines.mpo.presets import control_config, smoke_config
    from baselines.mpo.train import CHECKPOINT_NAME, Trainer

    recurrent = dict(use_lstm=True, sequence_length=10, sequence_period=5, burn_in=5,
                     lstm_size=128, batch_size=16) if args.lstm else {}
    make = smoke_config if args.smoke else control_config
    steps = 2_000 if args.smoke else args.steps
    cfg = make(seed=args.seed, checkpoint_every=args.checkpoint_every, num_envs=args.num_envs,
               eval_every=0 if args.smoke else args.eval_every, **replay_overrides(args),
               **recurrent)
    out = Path(args.checkpoint_dir or default_checkpoint_dir(args.env, args.seed))
    trainer = Trainer(args.env, cfg, checkpoint_dir=out)
    before = trainer.evaluate(3) if args.smoke else None
    history = trainer.train(steps, progress=not args.no_progress)
    final = trainer.evaluate(cfg.eval_episodes)
    for s, r in history.evals:
        print(f"eval  steps={s:<8d} return={r:.1f}")
    if before is not None:
        print(f"smoke: initial return {before:.1f}")
    print(f"final return {final:.1f} after {trainer.counters.env_steps} env steps, "
          f"{trainer.counters.learner_steps} learner steps")
    trainer.save_checkpoint(out / CHECKPOINT_NAME)
    print(f"checkpoint {out / CHECKPOINT_NAME}")
    if importlib.util.find_spec("baselines.policy") is not None:
        from baselines.policy import export_policy

        policy = export_policy(out / "policy", trainer, metadata={"env": args.env})
        print(f"policy     {policy}")
    return final
