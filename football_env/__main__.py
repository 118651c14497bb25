"""Watch a match: ``python -m football_env`` plays one match and writes match.mp4.

By default two teams of the best players the project ships play each other: scripted
BoxHead bots (``football_env.bots``: a chaser-shooter and a defender per team). ``--home``
and ``--away`` pick any registered policy (``random``, ``chaser``, ``chaser_shooter``,
``defender``; a comma-separated list is used in player order) or an exported policy file
(``NAME.json`` + ``NAME.safetensors``, run in NumPy). ``--walker humanoid`` plays the CMU
humanoid: without a trained policy file its players act at random and collapse within
seconds. No data or network needed.
"""

from __future__ import annotations

import argparse
import os
import time
from typing import Any

import football_env
from baselines.common.extras import install_hint
from baselines.common.progress import say
from football_env import constants
from football_env.cli import DefaultsHelpFormatter, match_policies, usage_error
from football_env.policies import POLICIES
from football_env.render import HARDWARE_SIZE, SOFTWARE_SIZE, overlay_scoreboard

#: The best team the project ships, per walker (player order; repeated for larger teams).
DEFAULT_TEAMS = {"boxhead": "chaser_shooter,defender", "humanoid": "random"}


def _parser() -> argparse.ArgumentParser:
    names = ", ".join(POLICIES)
    teams = "; ".join(f"{walker}: {team}" for walker, team in DEFAULT_TEAMS.items())
    parser = argparse.ArgumentParser(
        prog="python -m football_env", description=__doc__,
        formatter_class=DefaultsHelpFormatter)
    parser.add_argument("--walker", default="boxhead", choices=["boxhead", "humanoid"],
                        help="body of every player (the scripted bots play the BoxHead)")
    parser.add_argument("--home", default=None,
                        help=f"home team policies: {names}, or an exported policy file "
                             "(NAME.json + NAME.safetensors); comma-separated in player order "
                             f"(default: the walker's best shipped team, {teams})")
    parser.add_argument("--away", default=None, help="away team policies, as --home")
    parser.add_argument("--team-size", type=int, default=2, help="players per team")
    parser.add_argument("--time-limit", type=float, default=constants.TRAINING_TIME_LIMIT,
                        help="match length (s); the paper evaluates 90 s matches")
    parser.add_argument("--seed", type=int, default=0, help="pitch, kick-off and random seed")
    parser.add_argument("--video", default="match.mp4", help="mp4 path ('' for no video)")
    parser.add_argument("--video-every", type=int, default=2,
                        help="render every k-th control step (30 ms each)")
    parser.add_argument("--width", type=int, default=None,
                        help=f"video frame width (pixels; default {HARDWARE_SIZE[0]}, or "
                             f"{SOFTWARE_SIZE[0]} on a software renderer)")
    parser.add_argument("--height", type=int, default=None,
                        help=f"video frame height (pixels; default {HARDWARE_SIZE[1]}, or "
                             f"{SOFTWARE_SIZE[1]} on a software renderer)")
    return parser


def _video_writer(path: str, fps: float):
    if not path:
        return None
    try:
        import imageio.v2 as imageio

        return imageio.get_writer(path, fps=fps, codec="libx264", macro_block_size=2)
    except (ImportError, ValueError, RuntimeError) as error:  # no imageio / ffmpeg
        print(f"no video: {error}; install the video extra: {install_hint('video')}")
        return None


def _progress(total: int):
    """A progress bar over control steps (``baselines.common.progress``, tqdm)."""
    from baselines.common.progress import progress

    return progress(total=total, unit="step", desc="playing")


def _goal(info: dict[str, Any], agents: list[str]) -> tuple[int, str | None] | None:
    """(scoring team 0 / 1, scorer's name or None) of a goal step, else None."""
    if info["goal_team"] < 0:
        return None
    scorer = int(info["goal_scorer"])
    return int(info["goal_team"]), agents[scorer] if scorer >= 0 else None


def main(argv=None) -> dict:
    parser = _parser()
    args = parser.parse_args(argv)
    home_spec = args.home or DEFAULT_TEAMS[args.walker]
    away_spec = args.away or DEFAULT_TEAMS[args.walker]
    try:
        env = football_env.parallel_env(
            team_size=args.team_size, walker=args.walker, time_limit=args.time_limit,
            render_mode="rgb_array" if args.video else None,
            render_width=args.width, render_height=args.height,
        )
    except ValueError as error:  # an option out of range: one line, as argparse's
        usage_error(parser, error)
    policies = match_policies(parser, env, home_spec, away_spec, args.seed)
    writer = _video_writer(args.video, fps=1.0 / (constants.CONTROL_TIMESTEP * args.video_every))
    observations, infos = env.reset(seed=args.seed)
    agents = list(env.possible_agents)
    for policy in policies.values():
        policy.reset()
    print(f"match      {args.team_size}v{args.team_size} {args.walker}, {args.time_limit:g} s, "
          f"seed {args.seed}: home [{home_spec}] vs away [{away_spec}]")
    if "random" in (home_spec + "," + away_spec).split(",") and args.walker == "humanoid":
        print("note       humanoids acting at random collapse within seconds; pass a trained "
              "policy file with --home / --away to see them play")
    n_steps = int(round(args.time_limit / constants.CONTROL_TIMESTEP))
    touches = dict.fromkeys(agents, 0)
    fallen = dict.fromkeys(agents, 0)
    possession = [0, 0]
    steps = 0
    start = time.perf_counter()
    render_seconds = 0.0
    frames = 0
    bar = _progress(n_steps)
    score = (0, 0)

    timed = [0.0]  # seconds of frames 2-4 (the first one pays for the GL context)

    def render_frame() -> None:
        nonlocal writer, render_seconds, frames
        tick = time.perf_counter()
        try:
            frame = env.render()
            renderer = env._renderer
        except RuntimeError as error:  # no offscreen GL here: play on without video
            say(f"no video: {error}")
            writer.close()
            writer = None
            return
        writer.append_data(overlay_scoreboard(frame, score, steps * env.control_timestep))
        seconds = time.perf_counter() - tick
        render_seconds += seconds
        frames += 1
        if 1 < frames <= 4:
            timed[0] += seconds
        if frames == 4:
            per_frame = timed[0] / 3
            total = per_frame * (n_steps // args.video_every - 3)
            say(f"rendering  {renderer.describe()}, {renderer.width}x{renderer.height}: "
                  f"{per_frame:.2f} s/frame, about {total / 60:.1f} min more for the video")

    try:
        if writer:
            render_frame()
        while env.agents:
            actions = {a: policies[a](observations[a]) for a in env.agents}
            observations, _, _, _, infos = env.step(actions)
            steps += 1
            info = infos[agents[0]]
            score = tuple(int(g) for g in info["score"])
            for agent in agents:
                touches[agent] += bool(infos[agent]["touched_ball"])
                fallen[agent] += bool(infos[agent]["fallen"])
            team = int(info["possession"])  # -1 none, 0 home, 1 away
            if team >= 0:
                possession[team] += 1
            goal = _goal(info, agents)
            if goal is not None:
                scorer = f" ({goal[1]})" if goal[1] else ""
                message = (f"goal       {steps * env.control_timestep:5.1f} s  "
                           f"{('home', 'away')[goal[0]]}{scorer}  {score[0]}-{score[1]}")
                say(message)
            if writer and steps % args.video_every == 0:
                render_frame()
            if bar is not None:
                bar.update(1)
    finally:
        if bar is not None:
            bar.close()
        if writer:
            writer.close()
        env.close()
    elapsed = time.perf_counter() - start - render_seconds
    home, away = score
    owned = max(1, sum(possession))
    summary = {
        "score": (home, away),
        "steps": steps,
        "touches": touches,
        "possession_home": possession[0] / owned,
        "fallen_fraction": {a: fallen[a] / max(steps, 1) for a in agents},
        "steps_per_second": steps / max(elapsed, 1e-9),
        "render_seconds": render_seconds,
    }
    print(f"final score  home {home} - {away} away   ({steps} steps, "
          f"{steps * env.control_timestep:.1f} s)")
    if sum(possession):
        print(f"possession   home {summary['possession_home']:.0%} of the steps with a possessor")
    else:
        print("possession   nobody touched the ball")
    print("touches      " + ", ".join(f"{a} {n}" for a, n in touches.items()))
    fallen_text = ", ".join(f"{a} {f:.0%}" for a, f in summary["fallen_fraction"].items())
    print(f"fallen       {fallen_text} of the time")
    print(f"simulation   {summary['steps_per_second']:.0f} control steps/s (rendering excluded)")
    if writer:
        print(f"video        {os.path.abspath(args.video)} ({frames} frames, "
              f"{render_seconds:.0f} s to render)")
    return summary


if __name__ == "__main__":
    from baselines.common.commands import one_line_errors

    with one_line_errors("python -m football_env"):
        main()
