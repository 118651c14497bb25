"""``python -m baselines.pipeline``: the paper's three stages end to end (Sec. 3).

::

    python -m baselines.pipeline all --tiny --workdir DIR     # CI scale, minutes on 2 CPUs
    python -m baselines.pipeline stage3 --workdir DIR --resume

Stages and where they write (each stage resumes or skips what it already finished):

1. ``DIR/stage1``: ``python -m baselines.stage1 all`` (mocap -> experts -> NPMP decoder
   ``DIR/stage1/npmp/decoder.safetensors``).
2. ``DIR/priors/<drill>.safetensors``: ``python -m baselines.stage2 --workdir DIR`` (drill
   experts by PBT in the decoder's latent space, distilled into drill priors; its own
   bookkeeping also lives in ``DIR``).
3. ``DIR/stage3``: ``python -m baselines.stage3 --preset paper`` on the humanoid in the
   latent space of Stage 1's decoder, regularised toward Stage 2's four drill priors:
   ``elo.csv``, ``fitness.csv``, ``payoff.csv``, ``elo.png``, ``payoff.png``,
   ``summary.json``, ``policies/agent_<i>.json`` (every agent as one agent file).

``--preset paper`` (the default and only choice) selects every stage's paper configuration
(Stage 1 ``--preset paper``, Stage 2 ``--preset paper``, Stage 3 ``--preset paper``; weeks
of compute); ``--tiny`` shrinks each of them to CI scale while keeping the paper's setup
(NPMP latent actions, drill priors, 2v2 humanoids, LSTM agents).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

DRILLS = ("follow", "dribble", "kick_to_target", "shoot")


def decoder_path(workdir: Path) -> Path:
    return workdir / "stage1" / "npmp" / "decoder.safetensors"


def prior_paths(workdir: Path) -> list[Path]:
    return [workdir / "priors" / f"{d}.safetensors" for d in DRILLS]


def run_stage1(workdir: Path, tiny: bool, preset: str) -> Path:
    from baselines.stage1.cli import main as stage1

    decoder = decoder_path(workdir)
    if decoder.exists():
        print(f"stage 1: {decoder} exists, skipped")
        return decoder
    args = ["all", "--workdir", str(workdir / "stage1")]
    args += ["--tiny"] if tiny else ["--preset", preset]
    stage1(args)
    return decoder


def run_stage2(workdir: Path, decoder: Path, tiny: bool, preset: str) -> list[Path]:
    """``python -m baselines.stage2 --workdir DIR --decoder DECODER [--tiny]``: writes
    ``DIR/priors/<drill>.safetensors``; fails fast when Stage 2 is not installed."""
    priors = prior_paths(workdir)
    if all(p.exists() for p in priors):
        print(f"stage 2: {len(priors)} priors exist, skipped")
        return priors
    try:
        from baselines.stage2.cli import main as stage2
    except ImportError as error:
        raise SystemExit(
            "stage 2 is not available: baselines.stage2.cli.main is missing from this "
            f"checkout ({error}); it should write {', '.join(p.name for p in priors)} "
            "under DIR/priors") from error
    args = ["--workdir", str(workdir), "--decoder", str(decoder), "--no-progress",
            "--preset", preset]
    if tiny:
        args.append("--tiny")
    stage2(args)
    missing = [str(p) for p in priors if not p.exists()]
    if missing:
        raise SystemExit(f"stage 2 finished without writing {missing}")
    return priors


def run_stage3(workdir: Path, decoder: Path | None, priors: list[Path], tiny: bool,
               preset: str, backend: str, resume: bool) -> dict[str, Any]:
    from baselines.stage3.cli import main as stage3

    args = ["--workdir", str(workdir / "stage3"), "--walker", "humanoid", "--backend", backend,
            "--no-progress", "--preset", preset]
    if tiny:
        args.append("--tiny")
    if decoder is not None:
        args += ["--decoder", str(decoder)]
    if priors:
        args += ["--priors", *map(str, priors)]
    if resume or (workdir / "stage3" / "league.json").exists():
        args.append("--resume")
    return stage3(args)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m baselines.pipeline", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("command", choices=("all", "stage1", "stage2", "stage3"),
                   help="which stages to run (all = 1 -> 2 -> 3)")
    p.add_argument("--workdir", type=Path, required=True, help="folder of the whole pipeline")
    p.add_argument("--tiny", action="store_true", help="CI scale for every stage")
    p.add_argument("--preset", default="paper", choices=("paper",),
                   help="full-scale configuration of every stage (without --tiny)")
    p.add_argument("--backend", choices=("local", "ray"), default="local",
                   help="Stage 3 runtime (see python -m baselines.stage3 --help)")
    p.add_argument("--resume", action="store_true", help="continue Stage 3 in the workdir")
    return p


def main(argv: list[str] | None = None) -> dict[str, Any]:
    args = build_parser().parse_args(argv)
    workdir: Path = args.workdir
    workdir.mkdir(parents=True, exist_ok=True)
    from baselines.common.files import remove_stale_temporaries

    remove_stale_temporaries(workdir)
    out: dict[str, Any] = {}
    decoder = decoder_path(workdir)
    if args.command in ("all", "stage1"):
        decoder = run_stage1(workdir, args.tiny, args.preset)
        out["decoder"] = str(decoder)
    priors = prior_paths(workdir)
    if args.command in ("all", "stage2"):
        priors = run_stage2(workdir, decoder, args.tiny, args.preset)
        out["priors"] = [str(p) for p in priors]
    if args.command in ("all", "stage3"):
        out["stage3"] = run_stage3(workdir, decoder, priors, args.tiny, args.preset,
                                   args.backend, args.resume)
    print(json.dumps({k: v for k, v in out.items() if k != "stage3"}, indent=1))
    return out


if __name__ == "__main__":
    from baselines.common.commands import one_line_errors

    with one_line_errors("python -m baselines.pipeline"):
        main()
