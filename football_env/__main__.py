"""Play one match on the embedded defaults: ``python -m football_env``.

Every player acts uniformly at random (the paper's weakest evaluator); the
command prints the score and a few statistics, and writes an mp4 when
offscreen rendering and imageio are available. No data or network needed.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import football_env


def _parse(argv=None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="python -m football_env", description=__doc__)
    parser.add_argument("--team-size", type=int, default=2)
    parser.add_argument("--walker", default="humanoid", choices=["humanoid", "boxhead"])
    parser.add_argument("--time-limit", type=float, default=45.0, help="match length (s)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--video", default="match.mp4", help="mp4 path ('' for none)")
    parser.add_argument("--video-every", type=int, default=2, help="render every k-th step")
    parser.add_argument("--width", type=int, default=480)
    parser.add_argument("--height", type=int, default=320)
    return parser.parse_args(argv)


def _video_writer(path: str, fps: float):
    if not path:
        return None
    try:
        import imageio.v2 as imageio

        return imageio.get_writer(path, fps=fps, macro_block_size=8)
    except (ImportError, ValueError, RuntimeError) as error:  # no imageio / ffmpeg
        print(f"no video: {error}")
        return None


def main(argv=None) -> dict:
    args = _parse(argv)
    writer = _video_writer(args.video, fps=1.0 / (0.03 * args.video_every))
    env = football_env.parallel_env(
        team_size=args.team_size, walker=args.walker, time_limit=args.time_limit,
        render_mode="rgb_array" if writer else None,
        render_width=args.width, render_height=args.height,
    )
    rng = np.random.default_rng(args.seed)
    env.reset(seed=args.seed)
    agents = list(env.possible_agents)
    touches = dict.fromkeys(agents, 0)
    fallen = dict.fromkeys(agents, 0)
    possession = {"home": 0, "away": 0}
    steps = 0
    start = time.perf_counter()
    render_seconds = 0.0
    try:
        while env.agents:
            actions = {a: rng.uniform(-1, 1, env.action_space(a).shape) for a in env.agents}
            _, _, _, _, infos = env.step(actions)
            steps += 1
            for agent in agents:
                touches[agent] += infos[agent]["touched_ball"]
                fallen[agent] += infos[agent]["fallen"]
            team = infos[agents[0]]["possession"]  # -1 none, 0 home, 1 away
            if team >= 0:
                possession[("home", "away")[team]] += 1
            if writer and steps % args.video_every == 0:
                tick = time.perf_counter()
                try:
                    writer.append_data(env.render())
                except RuntimeError as error:  # no offscreen GL here: play on without video
                    print(f"no video: {error}")
                    writer.close()
                    writer = None
                render_seconds += time.perf_counter() - tick
    finally:
        if writer:
            writer.close()
        env.close()
    elapsed = time.perf_counter() - start - render_seconds
    home, away = (int(g) for g in infos[agents[0]]["score"])
    owned = max(1, sum(possession.values()))
    summary = {
        "score": (home, away),
        "steps": steps,
        "touches": touches,
        "possession_home": possession["home"] / owned,
        "fallen_fraction": {a: fallen[a] / steps for a in agents},
        "steps_per_second": steps / max(elapsed, 1e-9),
    }
    print(f"final score  home {home} - {away} away   ({steps} steps, {steps * 0.03:.1f} s)")
    if sum(possession.values()):
        print(f"possession   home {summary['possession_home']:.0%} of the steps with a possessor")
    else:
        print("possession   nobody touched the ball")
    print("touches      " + ", ".join(f"{a} {n}" for a, n in touches.items()))
    fallen_text = ", ".join(f"{a} {f:.0%}" for a, f in summary["fallen_fraction"].items())
    print(f"fallen       {fallen_text} of the time")
    print(f"simulation   {summary['steps_per_second']:.0f} control steps/s (rendering excluded)")
    if writer:
        print(f"video        {args.video}")
    return summary


if __name__ == "__main__":
    main()
