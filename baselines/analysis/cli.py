"""Command line: ``python -m baselines.analysis COMMAND``: ``report``, ``record``, ``video``,
``info`` (docs/recording.md) and ``cpd``, ``probe``, ``knowledge``, ``prior-kl``
(docs/knowledge.md)."""

from __future__ import annotations

import argparse
import json
from collections.abc import Sequence
from pathlib import Path

from baselines.analysis.recording import load_recording


def _record(args: argparse.Namespace) -> None:
    import football_env
    from baselines.analysis.recorder import RecordingWrapper, play_episode
    from baselines.common.progress import progress
    from football_env.__main__ import DEFAULT_TEAMS
    from football_env.cli import match_policies, usage_error

    kwargs = {"team_size": args.team_size, "time_limit": args.time_limit, "walker": args.walker}
    try:
        env = football_env.parallel_env(**kwargs)
    except ValueError as error:  # an option out of range: one line, as argparse's
        usage_error(args.parser, error)
    home = args.home or DEFAULT_TEAMS[args.walker]
    away = args.away or DEFAULT_TEAMS[args.walker]
    policies = match_policies(args.parser, env, home, away, args.seed)
    out = Path(args.out)
    metadata = {"teams": {"home": args.home_label, "away": args.away_label},
                "policies": {"home": home, "away": away}}
    print(f"match      {args.team_size}v{args.team_size} {args.walker}, {args.time_limit:g} s, "
          f"seed {args.seed}: home [{home}] vs away [{away}]")
    wrapper = RecordingWrapper(env, out.parent, prefix=f".{out.stem}", metadata=metadata)
    bar = progress(total=int(round(args.time_limit / env.control_timestep)), unit="step",
                   desc="recording")
    try:
        path = play_episode(wrapper, policies, seed=args.seed, bar=bar)
    finally:
        bar.close()
        wrapper.close()
    if path is None:
        raise SystemExit("episode ended before any step was played")
    path.replace(out)
    rec = load_recording(out)
    home_goals, away_goals = int((rec.goal > 0).sum()), int((rec.goal < 0).sum())
    print(f"final score  home {home_goals} - {away_goals} away   ({rec.n_steps - 1} steps, "
          f"{rec.duration:.1f} s)")
    print(f"recording    {out}")


def _report(args: argparse.Namespace) -> None:
    from baselines.common.extras import require

    require("matplotlib", "for the report figures")
    require("mplsoccer", "for the report figures")
    require("scipy", "for the OBSO models")
    from baselines.analysis.report import write_report

    print(write_report(args.recordings, args.out, nx=args.grid,
                       obso_min_range=args.obso_min_range))


def _video(args: argparse.Namespace) -> None:
    from baselines.analysis.video import make_render_env, write_video
    from baselines.common.extras import require

    require("imageio", "to write mp4 videos")

    from football_env.gl import RenderingUnavailable

    rec = load_recording(args.recording)
    env = make_render_env(rec, render_width=args.width, render_height=args.height)
    try:
        print(write_video(rec, args.out, env=env, stride=args.stride))
    except RenderingUnavailable as error:  # no GL here: one line, no traceback
        raise SystemExit(f"no video: {error}") from None
    finally:
        env.close()


def _info(args: argparse.Namespace) -> None:
    rec = load_recording(args.recording)
    print(json.dumps({"agents": rec.agents, "team_size": rec.team_size, "steps": rec.n_steps,
                      "duration_s": rec.duration, "goals": int((rec.goal != 0).sum()),
                      # the recording's channel names (a report field, not an env info key)
                      "reward_channels": rec.reward_names, "has_qpos": rec.qpos is not None,
                      "metadata": rec.metadata}, indent=2))


def main(argv: Sequence[str] | None = None) -> None:
    from football_env.cli import DefaultsHelpFormatter as fmt
    from football_env.constants import EVALUATION_TIME_LIMIT
    from football_env.policies import POLICIES
    parser = argparse.ArgumentParser(prog="python -m baselines.analysis",
                                     description=__doc__, formatter_class=fmt)
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("report", help="statistics table and figures for recordings",
                       description="Behaviour statistics (paper Table 'Behaviour statistics') "
                       "and figures for recordings, as report.md + PNG + statistics.json. "
                       "Needs the analysis extra.", formatter_class=fmt)
    p.add_argument("recordings", nargs="+", help="recording files (.npz)")
    p.add_argument("--out", required=True, help="output directory")
    p.add_argument("--grid", type=int, default=48,
                   help="pitch-control / OBSO grid cells along the pitch length")
    p.add_argument("--obso-min-range", type=float, default=15.0,
                   help="minimum pass range (m) for receiver OBSO (paper: 15; appendix: 5)")
    p.set_defaults(fn=_report)

    names = ", ".join(POLICIES)
    p = sub.add_parser("record", help="play and record one match",
                       description="Play one match and record it (paper protocol: "
                       f"{EVALUATION_TIME_LIMIT:g} s episodes).", formatter_class=fmt)
    p.add_argument("--out", required=True, help="recording file (.npz)")
    p.add_argument("--team-size", type=int, default=2, help="players per team")
    p.add_argument("--time-limit", type=float, default=EVALUATION_TIME_LIMIT,
                   help="episode length (s); the paper evaluates 90 s episodes")
    p.add_argument("--seed", type=int, default=0, help="pitch, kick-off and policy seed")
    p.add_argument("--walker", choices=("boxhead", "humanoid"), default="boxhead",
                   help="body of every player")
    p.add_argument("--home", default=None,
                   help=f"home policies ({names}, or an exported policy file), comma-separated "
                        "in player order (default: the walker's best shipped team, as "
                        "python -m football_env)")
    p.add_argument("--away", default=None, help="away policies, as --home")
    p.add_argument("--home-label", default="home",
                   help="team label the report groups episodes by")
    p.add_argument("--away-label", default="away", help="as --home-label, for away")
    p.set_defaults(fn=_record, parser=p)

    p = sub.add_parser("video", help="render a recording to mp4",
                       description="Replay a recording into an mp4 with score and clock "
                       "(needs the video extra).", formatter_class=fmt)
    p.add_argument("recording", help="recording file (.npz) with qpos")
    p.add_argument("--out", required=True, help="mp4 path")
    p.add_argument("--stride", type=int, default=1, help="render every n-th recorded step")
    p.add_argument("--width", type=int, default=None,
                   help="frame width (pixels; default 960, 640 on a software renderer)")
    p.add_argument("--height", type=int, default=None,
                   help="frame height (pixels; default 540, 360 on a software renderer)")
    p.set_defaults(fn=_video)

    p = sub.add_parser("info", help="summary of a recording file", formatter_class=fmt)
    p.add_argument("recording", help="recording file (.npz)")
    p.set_defaults(fn=_info)

    _register_knowledge_commands(sub)
    args = parser.parse_args(argv)
    args.fn(args)


def _defaults_formatter() -> type[argparse.HelpFormatter]:
    from football_env.cli import DefaultsHelpFormatter

    return DefaultsHelpFormatter


def _register_knowledge_commands(sub: argparse._SubParsersAction) -> None:
    """``cpd``, ``probe``, ``knowledge``, ``prior-kl`` (docs/knowledge.md)."""
    from baselines.analysis import cpd, knowledge, pass_value, prior_kl

    for module in (cpd, pass_value, knowledge, prior_kl):
        module.register(sub)
    for parser in sub.choices.values():  # every option with its default, as the others
        parser.formatter_class = _defaults_formatter()
