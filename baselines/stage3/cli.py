"""``python -m baselines.stage3``: train a football population (paper Sec. 3.4).

Examples::

    python -m baselines.stage3 --walker boxhead --population 4 --minutes 90 --workdir runs/s3
    python -m baselines.stage3 --workdir runs/s3 --resume --minutes 120   # extend a run
    python -m baselines.stage3 --tiny --workdir /tmp/s3                   # CI smoke run
    python -m baselines.stage3 --preset paper --tiny --priors D/priors/*.safetensors \\
        --workdir /tmp/p3                    # the paper's setup at CI scale (humanoid, NPMP)
    python -m baselines.stage3 --backend ray --workers 2 --workdir runs/s3r
    python -m baselines.stage3 --workdir runs/gen2 --regularise-to \\
        runs/s3/evaluators/snapshot_3.safetensors --generation 2        # 2nd generation
"""

from __future__ import annotations

import argparse
import json
import shlex
import sys
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

from baselines.stage3.config import ABLATIONS, PRESET_NOTES, PRESETS

#: The file in a run's workdir listing the commands that trained it.
COMMANDS_FILE = "commands.txt"


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m baselines.stage3", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--workdir", required=True, help="folder of the run (created)")
    p.add_argument("--resume", action="store_true",
                   help="continue the run in --workdir (its saved config wins, budgets may grow)")
    p.add_argument("--tiny", action="store_true",
                   help="shrink the chosen preset to CI scale (seconds-long matches, tiny "
                        "networks), keeping its body, action space, priors and evaluators")
    p.add_argument("--preset", choices=sorted(PRESETS), default="boxhead",
                   help="configuration preset (default boxhead): "
                        + "; ".join(f"{k}: {v}" for k, v in PRESET_NOTES.items()))
    p.add_argument("--walker", choices=("boxhead", "humanoid"), default=None,
                   help="player body (default: the preset's, boxhead)")
    p.add_argument("--team-size", type=int, default=None, help="players per team (1 or 2)")
    p.add_argument("--population", type=int, default=None, help="agents in the population")
    p.add_argument("--minutes", type=float, default=None, help="wall-clock budget (all resumes)")
    p.add_argument("--max-env-steps", type=int, default=None,
                   help="stop after this many env steps (players x control steps); 0 = no limit")
    p.add_argument("--ablation", choices=sorted(ABLATIONS), default=None,
                   help="Sec. 7 ablation: full (default), sparse, no_priors (lambda 0: no "
                        "prior-KL at all), coordination")
    p.add_argument("--eval-matches", type=int, default=None,
                   help="evaluation matches per agent per round (paper: 64)")
    p.add_argument("--eval-every", type=int, default=None, help="env steps between Elo rounds")
    p.add_argument("--train-seconds", type=float, default=None,
                   help="training match length in seconds (paper: 45)")
    p.add_argument("--eval-seconds", type=float, default=None,
                   help="evaluation match length in seconds (paper: 90)")
    p.add_argument("--past-opponents", type=float, default=None,
                   help="share of training matches against frozen earlier agents "
                        "(fictitious self-play; not in the paper: default 0)")
    p.add_argument("--bot-opponents", type=float, default=None,
                   help="share of training matches against --training-bots (not in the "
                        "paper: default 0); those leave the evaluator pool")
    p.add_argument("--training-bots", nargs="*", default=None,
                   help="built-in evaluators trained against, e.g. chaser_shooter defender")
    p.add_argument("--channel-settings", type=json.loads, default=None, metavar="JSON",
                   help="starting alpha / gamma of named reward channels, replacing the "
                        "preset's, e.g. '{\"velocity_ball_to_goal\": {\"gamma\": 0.9}}'")
    p.add_argument("--evaluators", nargs="*", default=None,
                   help="evaluator names or snapshot files (default: random + scripted bots)")
    p.add_argument("--decoder", default=None,
                   help="NPMP decoder (Stage 1 file, or a shipped decoder's name) to act in "
                        "its latent space (humanoid; --preset paper: npmp_decoder_2019)")
    p.add_argument("--priors", nargs="*", default=None,
                   help="drill prior files from Stage 2 (--preset paper: the shipped humanoid "
                        "priors when the package has them)")
    p.add_argument("--regularise-to", default=None,
                   help="policy file to regularise toward: the best 1st-generation agent, "
                        "or a teacher prior (python -m baselines.stage3.teacher)")
    p.add_argument("--prior-lambda", type=float, nargs=2, default=None, metavar=("LOW", "HIGH"),
                   help="initial range of the prior-KL weight lambda (log-uniform; PBT "
                        "mutates it; default 1e-3 1e-1)")
    p.add_argument("--generation", type=int, default=None, help="generation number (logged)")
    p.add_argument("--seed", type=int, default=None)
    p.add_argument("--backend", choices=("local", "ray"), default="local",
                   help="local: one process; ray: workers and learners as Ray actors")
    p.add_argument("--workers", type=int, default=1, help="match workers")
    p.add_argument("--matches-per-worker", type=int, default=None,
                   help="training matches each worker plays at once in one vector env "
                        "(matches per round = workers x this; default: the preset's)")
    p.add_argument("--ray-address", default=None,
                   help="ray.init(address=...) of an existing cluster (default: local instance)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    return p


def config_from_args(args: argparse.Namespace) -> Any:
    overrides = {k: v for k, v in {
        "walker": args.walker, "team_size": args.team_size, "population": args.population,
        "minutes": args.minutes, "max_env_steps": args.max_env_steps, "ablation": args.ablation,
        "eval_matches": args.eval_matches, "eval_every_steps": args.eval_every,
        "matches_per_worker": args.matches_per_worker,
        "train_time_limit": args.train_seconds, "eval_time_limit": args.eval_seconds,
        "past_opponents": args.past_opponents, "channel_settings": args.channel_settings,
        "bot_opponents": args.bot_opponents,
        "training_bots": tuple(args.training_bots) if args.training_bots is not None else None,
        "evaluators": tuple(args.evaluators) if args.evaluators is not None else None,
        "decoder": args.decoder, "priors": tuple(args.priors) if args.priors else None,
        "regularise_to": args.regularise_to, "generation": args.generation, "seed": args.seed,
        "prior_lambda_range": tuple(args.prior_lambda) if args.prior_lambda else None,
    }.items() if v is not None}
    if args.tiny:
        from baselines.stage3.config import tiny

        return tiny("boxhead" if args.preset == "tiny" else args.preset, **overrides)
    return PRESETS[args.preset](**overrides)


def record_command(workdir: str | Path, argv: list[str]) -> None:
    """Appends this invocation to ``workdir/commands.txt`` (UTC time, tab, the command):
    the run's provenance, resumes included (``benchmarks/league_boxhead.py --ship``)."""
    stamp = datetime.now(timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")
    with (Path(workdir) / COMMANDS_FILE).open("a") as f:
        f.write(f"{stamp}\tpython -m baselines.stage3 {shlex.join(argv)}\n")


def recorded_commands(workdir: str | Path) -> list[str]:
    """The commands ``record_command`` wrote for ``workdir``, oldest first."""
    path = Path(workdir) / COMMANDS_FILE
    if not path.exists():
        raise FileNotFoundError(f"{path} not found: the run was not started by this version "
                                "of python -m baselines.stage3")
    return [line.split("\t", 1)[1] for line in path.read_text().splitlines() if "\t" in line]


def main(argv: list[str] | None = None) -> dict[str, Any]:
    from baselines.common.extras import require

    argv = sys.argv[1:] if argv is None else list(argv)
    args = build_parser().parse_args(argv)  # --help works without torch
    require("torch", "to train Stage 3")
    from baselines.stage3.train import Stage3Run

    config = config_from_args(args)
    reason = None if args.resume else config.missing_priors()
    if reason:
        raise SystemExit(f"stage3: {reason}")
    run = Stage3Run(config, args.workdir, resume=args.resume, backend=args.backend,
                    num_workers=args.workers, ray_address=args.ray_address,
                    show_progress=not args.no_progress)
    record_command(args.workdir, argv)
    try:
        summary = run.run()
    finally:
        run.close()
    print(json.dumps(summary, indent=1))
    return summary
