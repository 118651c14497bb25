"""Command line: ``python -m baselines.stage2 --workdir DIR [--decoder PATH] [--tiny]``.

Trains a population of MPO drill experts per drill through the Stage 1 decoder (``--decoder``,
else the one shipped with the package, ``wrappers/data``), picks the
best by fitness and distils it into ``DIR/priors/<drill>.safetensors`` (+ ``.json``).
``--walker boxhead`` trains on BoxHead's raw actions (no decoder). The experts optimise the
drill's shaping channels with PBT-evolved weights and discounts (``--channels env``: the env
reward alone, the ablation). Rerunning the same command resumes where it stopped.
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path

from baselines.mpo.cli import add_replay_arguments, replay_overrides
from baselines.stage2.config import CHANNEL_MODES, DRILL_IDS, PRESETS


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m baselines.stage2",
                                description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    p.add_argument("--workdir", type=Path, required=True,
                   help="output folder (populations, experts, priors/); reruns resume")
    p.add_argument("--decoder", type=Path, default=None,
                   help="Stage 1 decoder.safetensors for the humanoid (None: the decoder "
                        "shipped with the package)")
    p.add_argument("--walker", choices=("humanoid", "boxhead"), default="humanoid",
                   help="boxhead: raw actions, no decoder")
    p.add_argument("--preset", choices=("default", "paper"), default="default",
                   help="default: 4 feed-forward experts per drill, scaled for one machine; "
                        "paper: the paper's budgets (5e9 env steps per drill, follow 2.5e9), "
                        "16 LSTM experts, 4 distillation seeds of 1e6 steps")
    p.add_argument("--tiny", action="store_true",
                   help="shrink the preset to a smoke run: 2 members, 2 short rounds, tiny "
                        "networks (keeping recurrent experts recurrent)")
    p.add_argument("--channels", choices=CHANNEL_MODES, default="paper",
                   help="paper: the drill's shaping channels (appendix 'Shaping Rewards') as "
                        "MPO reward channels, each channel's alpha and gamma evolved by PBT "
                        "beside the learning rates; env: the drill's env reward alone, only "
                        "the learning rates evolved (the ablation; Stage 2 before issue 32)")
    p.add_argument("--drills", nargs="+", choices=sorted(DRILL_IDS), default=None,
                   help="drills to run (default: all four)")
    p.add_argument("--population", type=int, default=None, help="members per drill")
    p.add_argument("--rounds", type=int, default=None, help="PBT rounds per drill")
    p.add_argument("--steps-per-round", type=int, default=None,
                   help="env steps each member trains per round")
    p.add_argument("--eval-episodes", type=int, default=None,
                   help="episodes per fitness evaluation")
    p.add_argument("--no-evolve", action="store_true",
                   help="independent members (no inheritance / mutation)")
    p.add_argument("--distill-steps", type=int, default=None,
                   help="gradient steps per distillation seed")
    p.add_argument("--distill-episodes", type=int, default=None,
                   help="expert episodes collected for distillation")
    add_replay_arguments(p, "experts' ")
    p.add_argument("--seed", type=int, default=0, help="seed of the populations and experts")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    return p


def main(argv: Sequence[str] | None = None) -> dict:
    args = build_parser().parse_args(argv)
    kw = dict(walker=args.walker, seed=args.seed, channels=args.channels)
    cfg = PRESETS["tiny"](args.preset, **kw) if args.tiny else PRESETS[args.preset](**kw)
    if args.drills:
        cfg.drills = tuple(args.drills)
    pop = cfg.population
    for name, value in (("size", args.population), ("rounds", args.rounds),
                        ("steps_per_round", args.steps_per_round),
                        ("eval_episodes", args.eval_episodes)):
        if value is not None:
            pop = replace(pop, **{name: value})
    if args.no_evolve:
        pop = replace(pop, evolve=False)
    cfg.population = pop
    cfg.mpo = replace(cfg.mpo, **replay_overrides(args))
    if args.distill_steps is not None:
        cfg.distill = replace(cfg.distill, steps=args.distill_steps)
    if args.distill_episodes is not None:
        cfg.distill = replace(cfg.distill, episodes=args.distill_episodes)
    from baselines.common.extras import require

    require("torch", "to train Stage 2 drill experts")
    from baselines.stage2.run import run_stage2

    try:
        summary = run_stage2(cfg, args.workdir, args.decoder, show_progress=not args.no_progress)
    except (ValueError, FileNotFoundError) as error:
        raise SystemExit(f"stage2: {error}") from error
    for d in summary["drills"]:
        print(f"{d['drill']:15s} best fitness {d['expert_fitness']:.3f}  prior KL "
              f"{d['distillation_loss']:.4f}  -> {d['prior']}")
    print(json.dumps({"summary": str(args.workdir / "stage2.json")}))
    return summary
