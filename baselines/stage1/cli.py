"""Command line of Stage 1: ``python -m baselines.stage1 <command> --workdir DIR [--tiny]``.

Files in ``DIR``: ``clips.npz`` (convert), ``experts/<snippet>.safetensors|.json`` (track;
the shareable experts) beside ``experts/<snippet>.zip`` (SB3 resume checkpoints: private to
this folder, they unpickle on load, so never resume from a folder you did not write),
``rollouts.h5`` (rollout), ``npmp/npmp.pt``, ``npmp/decoder.safetensors`` and ``.json``
(distill), ``evaluation.json`` and ``evaluation.png`` (evaluate; the picture needs
matplotlib, the ``analysis`` extra; with the ``video`` extra also ``decoder_tracking.mp4``
and ``random_latents.mp4``). ``dagger`` appends rollouts of the NPMP in the loop, labelled
by the experts, to ``rollouts.h5`` for a further ``distill``; ``ship`` copies the decoder,
with the evaluation's means added to its provenance, to the package's shipped decoder
(``wrappers/data``). ``all`` runs convert, track, rollout, distill, the preset's DAgger
rounds (each a ``dagger`` and a further ``distill``) and evaluate. Every command resumes or
overwrites its own outputs only. Mocap: ``--mocap DIR``, else ``$HUMANOID_FOOTBALL_MOCAP``,
else the user data folder that ``python -m baselines.mocap download`` fills.
"""

from __future__ import annotations

import argparse
import json
from dataclasses import replace
from pathlib import Path

from baselines.common.extras import require
from baselines.common.files import remove_stale_temporaries, write_json
from baselines.common.provenance import code_version, command_line
from baselines.mocap.paths import (
    MOCAP_ENV,
    default_mocap_dir,
    require_mocap_dir,
    shipped_mocap_dir,
)
from baselines.stage1.config import PRESETS, Stage1Config


def _config(args) -> Stage1Config:
    cfg = PRESETS["tiny" if args.tiny else args.preset]()
    if args.clips:
        cfg.data = replace(cfg.data, clips=tuple(args.clips))
    if args.expert_steps is not None:
        cfg.track = replace(cfg.track, timesteps=args.expert_steps)
    if args.distill_steps is not None:
        cfg.npmp = replace(cfg.npmp, steps=args.distill_steps)
    if args.beta is not None:
        cfg.npmp = replace(cfg.npmp, beta=args.beta)
    if args.rollouts is not None:
        cfg.rollout = replace(cfg.rollout, rollouts_per_expert=args.rollouts)
    if args.action_noise is not None:
        cfg.rollout = replace(cfg.rollout, action_noise=args.action_noise)
    if args.walker_version is not None:
        cfg.walker_version = args.walker_version
    cfg.seed = args.seed
    return cfg


def _snippets(workdir: Path):
    from baselines.mocap.clip import load_clips

    path = workdir / "clips.npz"
    if not path.exists():
        raise SystemExit(f"{path} not found: run `python -m baselines.stage1 convert` first")
    return load_clips(path)


def cmd_convert(args, cfg: Stage1Config, workdir: Path) -> None:
    from baselines.mocap import HumanoidKinematics, cut_snippets, save_clips
    from baselines.mocap.cmu import find_amc_files, load_amc_clip
    from baselines.mocap.hdf5 import load_hdf5_clips
    from football_env.scene import Scene

    kin = HumanoidKinematics(Scene(1, 0, walker_version=cfg.walker_version,
                                   control_timestep=cfg.control_timestep))
    clips = []
    if args.hdf5:
        clips += load_hdf5_clips(args.hdf5, kin.joint_names, dt=cfg.control_timestep)
    else:
        try:
            folder = require_mocap_dir(args.mocap, cfg.data.clips)
        except FileNotFoundError as error:
            raise SystemExit(str(error)) from None
        if folder == shipped_mocap_dir():
            print(f"mocap: the {len(cfg.data.clips)} CMU clips shipped with the package "
                  f"({folder}; mocap.cs.cmu.edu, credits in its README.md)")
        for asf, amc in find_amc_files(folder, list(cfg.data.clips) or None):
            clips.append(load_amc_clip(asf, amc, kin))
    snippets = [s for c in clips
                for s in cut_snippets(c, cfg.data.min_seconds, cfg.data.max_seconds)]
    save_clips(workdir / "clips.npz", snippets, walker_version=cfg.walker_version)
    for s in snippets:
        print(f"{s.name:12s} {s.num_steps:4d} steps {s.duration:5.2f} s")
    print(f"{len(snippets)} snippets from {len(clips)} clips -> {workdir / 'clips.npz'}")


def cmd_track(args, cfg: Stage1Config, workdir: Path) -> None:
    from baselines.stage1.experts import train_experts

    records = train_experts(_snippets(workdir), cfg, workdir / "experts", args.backend,
                            args.ray_address)
    for r in records:
        print(f"{r['snippet']:12s} {r['timesteps']:8d} steps  tracked {r['tracked_fraction']:.2f}"
              f"  reward/step {r['mean_reward']:.3f}")
    mean = sum(r["tracked_fraction"] for r in records) / len(records)
    print(f"mean fraction of snippet tracked: {mean:.3f}")
    write_json(workdir / "experts" / "summary.json", records)


def cmd_rollout(args, cfg: Stage1Config, workdir: Path) -> None:
    from baselines.stage1.rollouts import collect

    rollouts = collect(_snippets(workdir), cfg, workdir / "experts", workdir / "rollouts.h5")
    steps = sum(len(r.action) for r in rollouts)
    print(f"{len(rollouts)} rollouts, {steps} steps -> {workdir / 'rollouts.h5'}")


def cmd_dagger(args, cfg: Stage1Config, workdir: Path) -> None:
    from baselines.npmp.train import load_npmp
    from baselines.stage1.rollouts import collect

    ckpt = workdir / "npmp" / "npmp.pt"
    if not ckpt.exists():
        raise SystemExit(f"{ckpt} not found: run `python -m baselines.stage1 distill` first")
    model, _ = load_npmp(ckpt)
    held = set(json.loads((workdir / "npmp" / "holdout.json").read_text()))
    training = [s for s in _snippets(workdir) if s.name not in held]  # held-out stay unseen
    added = collect(training, cfg, workdir / "experts", workdir / "rollouts.h5", model)
    steps = sum(len(r.action) for r in added)
    print(f"DAgger: {len(added)} rollouts, {steps} steps of the NPMP in the loop, labelled by "
          f"the experts, appended to {workdir / 'rollouts.h5'}; continue with `distill "
          "--distill-steps N` (N above the steps done)")


def cmd_distill(args, cfg: Stage1Config, workdir: Path, steps: int | None = None) -> None:
    """Distils to ``steps`` NPMP steps (None: ``cfg.npmp.steps``), resuming."""
    from baselines.npmp.train import distill, holdout_snippets
    from baselines.stage1.rollouts import read_rollouts

    steps = cfg.npmp.steps if steps is None else steps
    attrs, rollouts = read_rollouts(workdir / "rollouts.h5")
    held = holdout_snippets([r.snippet for r in rollouts], cfg.npmp.holdout_fraction, cfg.seed)
    train = [r for r in rollouts if r.snippet not in held]
    provenance = {"clips": sorted({r.snippet for r in train}), "held_out": held,
                  "dagger_rounds": int(attrs.get("dagger_rounds", 0)),
                  "config": cfg.as_dict(), "command": command_line("baselines.stage1"),
                  "code_version": code_version()}
    _, history = distill(train, attrs, replace(cfg.npmp, steps=steps), workdir / "npmp",
                         cfg.seed, provenance)
    write_json(workdir / "npmp" / "holdout.json", held)
    print(f"held out: {held}; final {history[-1]}")
    print(f"decoder -> {workdir / 'npmp' / 'decoder.safetensors'}")


def dagger_rounds(args, cfg: Stage1Config, workdir: Path) -> None:
    """The preset's DAgger rounds (part of ``all``): round r appends rollouts (skipped when
    ``rollouts.h5`` already holds it) and distils to ``npmp.steps + (r + 1) *
    dagger_distill_steps``."""
    from baselines.stage1.rollouts import dagger_rounds_done

    for r in range(cfg.rollout.dagger_rounds):
        if dagger_rounds_done(workdir / "rollouts.h5") <= r:
            cmd_dagger(args, cfg, workdir)
        cmd_distill(args, cfg, workdir,
                    cfg.npmp.steps + (r + 1) * cfg.rollout.dagger_distill_steps)


def cmd_evaluate(args, cfg: Stage1Config, workdir: Path) -> None:
    from baselines.npmp.train import load_npmp
    from baselines.stage1.evaluate import (
        compare_random,
        compare_tracking,
        evaluation_summary,
        weights_sha256,
    )

    snippets = _snippets(workdir)
    held = set(json.loads((workdir / "npmp" / "holdout.json").read_text()))
    model, _ = load_npmp(workdir / "npmp" / "npmp.pt")
    rows = compare_tracking(snippets, cfg, workdir / "experts", model)
    print(f"{'snippet':12s} {'split':8s} {'expert':>7s} {'npmp':>7s} {'hold':>7s}  (fraction "
          "tracked; reward/step)")
    for r in rows:
        split = "held-out" if r["snippet"] in held else "train"
        r["split"] = split
        print(f"{r['snippet']:12s} {split:8s} {r['expert_fraction']:7.2f} {r['npmp_fraction']:7.2f}"
              f" {r['hold_fraction']:7.2f}  ({r['expert_reward']:.3f}; {r['npmp_reward']:.3f};"
              f" {r['hold_reward']:.3f})")
    random = compare_random(cfg, workdir / "npmp" / "decoder.safetensors")
    evaluation = {"tracking": rows, "random": random,
                  "weights_sha256": weights_sha256(workdir / "npmp" / "decoder.safetensors")}
    summary = evaluation_summary(evaluation)
    for split in ("train", "held-out"):
        if split in summary:
            means = summary[split]
            print(f"{'mean':12s} {split:8s} " + " ".join(
                f"{means[k]:7.2f}" for k in ("expert", "npmp", "hold")))
    for name in ("random_latents", "random_joints"):
        v = summary[name]
        print(f"{name:15s} upright {v['upright_seconds']:5.2f} s, moved {v['distance_m']:.2f} m")
    print(f"upright time ratio (random latents / random joints): {summary['upright_ratio']:.2f}")
    write_json(workdir / "evaluation.json", evaluation)
    try:
        from baselines.stage1.plots import plot_evaluation

        plot_evaluation(evaluation, workdir / "evaluation.png")
        print(f"picture -> {workdir / 'evaluation.png'}")
    except ModuleNotFoundError as error:  # matplotlib is the optional "analysis" extra
        print(f"evaluation.png not written: {error}")
    try:
        import imageio  # noqa: F401  (the optional "video" extra)
    except ModuleNotFoundError:
        from baselines.common.extras import install_hint

        print(f"videos not written: needs the video extra ({install_hint('video')})")
        return
    from baselines.stage1.video import write_videos
    from football_env.gl import RenderingUnavailable

    try:
        paths = write_videos(snippets, held, cfg, model,
                             workdir / "npmp" / "decoder.safetensors", workdir)
    except RenderingUnavailable as error:  # no GL context on this machine
        print(f"videos not written: {error}")
        return
    for path in paths:
        print(f"video -> {path}")


def cmd_ship(args, cfg: Stage1Config, workdir: Path) -> None:
    from safetensors import safe_open
    from safetensors.numpy import save_file

    from baselines.common.files import atomic_path
    from baselines.stage1.evaluate import evaluation_summary, weights_sha256
    from wrappers.npmp import NPMPDecoder, shipped_decoder_path

    source = workdir / "npmp" / "decoder.safetensors"
    evaluation = workdir / "evaluation.json"
    if not evaluation.exists():
        raise SystemExit(f"{evaluation} not found: run `python -m baselines.stage1 evaluate` "
                         "first (the shipped file records its measured quality)")
    measured = json.loads(evaluation.read_text())
    if measured.get("weights_sha256") != weights_sha256(source):
        raise SystemExit(f"{evaluation} did not measure the current {source}: run `python -m "
                         "baselines.stage1 evaluate` again before shipping")
    decoder = NPMPDecoder.load(source)
    meta = dict(decoder.metadata)
    if "provenance" not in meta:
        raise SystemExit(f"{source} has no provenance: re-run `python -m baselines.stage1 "
                         "distill` with the same settings (it resumes and re-exports)")
    meta["provenance"] = dict(meta["provenance"], evaluation=evaluation_summary(measured))
    out = args.out or shipped_decoder_path(meta["walker_version"])
    out.parent.mkdir(parents=True, exist_ok=True)
    with safe_open(str(source), framework="numpy") as f:
        tensors = {name: f.get_tensor(name) for name in f.keys()}
    text = json.dumps(meta, indent=2)
    with atomic_path(out) as tmp:
        save_file(tensors, str(tmp), metadata={"npmp": text})
    write_json(out.with_suffix(".json"), meta)
    NPMPDecoder.load(out)
    print(f"decoder -> {out} ({out.stat().st_size / 1e6:.2f} MB)")


COMMANDS = {"convert": cmd_convert, "track": cmd_track, "rollout": cmd_rollout,
            "distill": cmd_distill, "evaluate": cmd_evaluate, "dagger": cmd_dagger,
            "ship": cmd_ship}


#: The steps of ``all``, in order ("dagger": the preset's rounds, ``dagger_rounds``).
ALL = ("convert", "track", "rollout", "distill", "dagger", "evaluate")

#: Optional modules each command needs, and the extra that provides them.
NEEDS = {"convert": (), "track": ("torch", "stable_baselines3"), "rollout": ("h5py",),
         "distill": ("torch", "h5py", "safetensors"), "evaluate": ("torch", "safetensors"),
         "dagger": ("torch", "h5py", "stable_baselines3"), "ship": ("safetensors",)}


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m baselines.stage1", description=__doc__,
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument("command", choices=[*COMMANDS, "all"],
                        help="step to run (all: every step in order)")
    parser.add_argument("--workdir", type=Path, default=Path("runs/stage1"),
                        help="folder of this run's files (see above)")
    parser.add_argument("--tiny", action="store_true",
                        help="minutes-on-2-CPUs configuration (--preset tiny)")
    parser.add_argument("--preset", choices=sorted(PRESETS), default="paper",
                        help="configuration preset")
    parser.add_argument("--walker-version", choices=("2019", "2020"), default=None,
                        help="CMU humanoid (None: the preset's, 2019 = the paper's body; "
                             "2020 = the 1.2x-rescaled MoCapAct/CoMic body)")
    parser.add_argument("--mocap", type=Path, default=None,
                        help=f"folder of ASF/AMC files (None: ${MOCAP_ENV}, else "
                             f"{default_mocap_dir()}; fill it with `python -m "
                             "baselines.mocap download`)")
    parser.add_argument("--hdf5", type=Path, default=None,
                        help="dm_control HDF5 mocap file (e.g. cmu_2020) instead of AMC files")
    parser.add_argument("--clips", nargs="*", default=None,
                        help="AMC clip names, e.g. 02_01 10_01 (None: the preset's)")
    parser.add_argument("--expert-steps", type=int, default=None,
                        help="PPO timesteps per expert (None: the preset's)")
    parser.add_argument("--rollouts", type=int, default=None,
                        help="rollouts per expert (None: the preset's)")
    parser.add_argument("--action-noise", type=float, default=None,
                        help="std of the Gaussian noise on the experts' actions in rollouts "
                             "(None: the preset's)")
    parser.add_argument("--distill-steps", type=int, default=None,
                        help="NPMP gradient steps (None: the preset's)")
    parser.add_argument("--beta", type=float, default=None,
                        help="weight of the NPMP's KL to its AR(1) prior (None: the preset's)")
    parser.add_argument("--seed", type=int, default=0, help="seed of every step")
    parser.add_argument("--out", type=Path, default=None,
                        help="ship: where the decoder goes (None: the package's shipped "
                             "decoder for its walker version, wrappers/data)")
    parser.add_argument("--backend", choices=("local", "ray"), default="local",
                        help="track: experts one after another (local) or one Ray task per "
                             "snippet (ray; the ray extra)")
    parser.add_argument("--ray-address", default=None,
                        help="ray.init(address=...) of a cluster (None: a local instance); "
                             "the workdir must be on a filesystem every node sees")
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    cfg = _config(args)
    workdir = args.workdir
    workdir.mkdir(parents=True, exist_ok=True)
    for stale in remove_stale_temporaries(workdir):
        print(f"removed {stale} (left by an interrupted write)")
    names = list(ALL) if args.command == "all" else [args.command]
    for module in dict.fromkeys(m for name in names for m in NEEDS[name]):
        require(module, f"by `python -m baselines.stage1 {args.command}`")
    for name in names:
        run = dagger_rounds if args.command == "all" and name == "dagger" else COMMANDS[name]
        run(args, cfg, workdir)
    return 0
