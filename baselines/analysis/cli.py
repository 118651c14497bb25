"""Command line: ``python -m baselines.analysis {report,record,video}``."""

from __future__ import annotations

import argparse
import json
from collections.abc import Sequence
from pathlib import Path

from baselines.analysis.recording import load_recording


def _record(args: argparse.Namespace) -> None:
    import football_env
    from baselines.analysis.policies import POLICIES
    from baselines.analysis.recorder import RecordingWrapper, play_episode

    kwargs = {"team_size": args.team_size, "time_limit": args.time_limit, "walker": args.walker}
    env = football_env.parallel_env(**kwargs)
    out = Path(args.out)
    metadata = {"teams": {"home": "home", "away": "away"}, "policy": args.policy}
    wrapper = RecordingWrapper(env, out.parent, prefix=f".{out.stem}", metadata=metadata)
    try:
        path = play_episode(wrapper, POLICIES[args.policy], seed=args.seed)
    finally:
        wrapper.close()
    if path is None:
        raise SystemExit("episode ended before any step was played")
    path.replace(out)
    print(out)


def _report(args: argparse.Namespace) -> None:
    from baselines.analysis.report import write_report

    print(write_report(args.recordings, args.out, nx=args.grid,
                       obso_min_range=args.obso_min_range))


def _video(args: argparse.Namespace) -> None:
    from baselines.analysis.video import make_render_env, write_video

    rec = load_recording(args.recording)
    env = make_render_env(rec, render_width=args.width, render_height=args.height)
    try:
        print(write_video(rec, args.out, env=env, stride=args.stride))
    finally:
        env.close()


def _info(args: argparse.Namespace) -> None:
    rec = load_recording(args.recording)
    print(json.dumps({"agents": rec.agents, "team_size": rec.team_size, "steps": rec.n_steps,
                      "duration_s": rec.duration, "goals": int((rec.goal != 0).sum()),
                      "reward_channels": rec.reward_names, "has_qpos": rec.qpos is not None,
                      "metadata": rec.metadata}, indent=2))


def main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m baselines.analysis",
                                     description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("report", help="statistics table and figures for recordings")
    p.add_argument("recordings", nargs="+")
    p.add_argument("--out", required=True, help="output directory")
    p.add_argument("--grid", type=int, default=48, help="pitch grid cells along the length")
    p.add_argument("--obso-min-range", type=float, default=15.0,
                   help="minimum pass range (m) for receiver OBSO (paper: 15; appendix: 5)")
    p.set_defaults(fn=_report)

    p = sub.add_parser("record", help="play and record one match with scripted players")
    p.add_argument("--out", required=True, help="recording file (.npz)")
    p.add_argument("--team-size", type=int, default=2)
    p.add_argument("--time-limit", type=float, default=45.0)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--walker", choices=("humanoid", "boxhead"), default="humanoid")
    p.add_argument("--policy", choices=("random", "chase"), default="random",
                   help="chase: run at the ball and kick it (boxhead only)")
    p.set_defaults(fn=_record)

    p = sub.add_parser("video", help="render a recording to mp4")
    p.add_argument("recording")
    p.add_argument("--out", required=True)
    p.add_argument("--stride", type=int, default=1, help="render every n-th step")
    p.add_argument("--width", type=int, default=640)
    p.add_argument("--height", type=int, default=480)
    p.set_defaults(fn=_video)

    p = sub.add_parser("info", help="summary of a recording file")
    p.add_argument("recording")
    p.set_defaults(fn=_info)

    _register_knowledge_commands(sub)
    args = parser.parse_args(argv)
    args.fn(args)


def _register_knowledge_commands(sub: argparse._SubParsersAction) -> None:
    """``cpd``, ``probe``, ``knowledge``, ``prior-kl`` (docs/knowledge.md)."""
    from baselines.analysis import cpd, knowledge, pass_value, prior_kl

    for module in (cpd, pass_value, knowledge, prior_kl):
        module.register(sub)
