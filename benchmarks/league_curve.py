"""Elo over training from a Stage 3 run's frozen top agents (issue 12's learning curve).

A run freezes its top agent at Elo rounds (``evaluators/snapshot_<k>`` and, with
``--past-opponents``, ``past/past_<k>``; each file records its ``env_steps``) and at the end
(``best_agent``). This script plays every such file against each held-out ``--opponents``
evaluator for ``--matches`` 1v1 matches of ``--seconds`` (the paper's protocol length, 90 s;
every file meets the same seeds), plays the opponents against each other so that their own
ratings are measured too, and fits Elo by maximum likelihood over all series at once
(``baselines.league.elo.fit_elo``; ``random`` = 1000, the paper's anchor). Intervals are the
2.5-97.5 % percentiles of refits on series resampled from their win / draw / loss shares
(parametric bootstrap); on the same refits, the last agent's rating minus the first's and
minus the best one's (``rise``: did the run's gain hold?). ``--reference NAME=SPEC`` adds
other policies (a teacher prior, a shipped team) on the same scale, drawn as horizontal
lines.

The in-run ``elo.csv`` is online Elo (K = 16) over the round's few short matches; this is
the paper's Sec. 4.2 measurement done after the fact on the frozen agents.

    python benchmarks/league_curve.py --workdir runs/league_teacher --matches 16 --jobs 2 \\
        --reference teacher=runs/teacher/shooter_dagger.safetensors

Writes ``WORKDIR/curve.json`` (series and fit), ``curve.csv`` and ``curve.png``.
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
from concurrent.futures import ProcessPoolExecutor
from itertools import combinations
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from league_boxhead import measure  # noqa: E402

from baselines.league.elo import Series, fit_elo  # noqa: E402
from baselines.league.plots import plot_rated_snapshots  # noqa: E402


def frozen_agents(workdir: Path) -> list[tuple[int, Path]]:
    """``(env_steps, file)`` of the run's frozen top agents, one per step count, in order."""
    found: dict[int, Path] = {}
    files = [*sorted(workdir.glob("evaluators/snapshot_*.json")),
             *sorted(workdir.glob("past/past_*.json")), workdir / "best_agent.json"]
    for path in files:
        if path.exists():
            steps = json.loads(path.read_text()).get("env_steps")
            if steps is not None:
                found.setdefault(int(steps), path)
    if not found:
        raise FileNotFoundError(f"no frozen agents (snapshot_*, past_*, best_agent) in {workdir}")
    return sorted(found.items())


def bootstrap(series: list[Series], draws: int, seed: int = 0) -> dict[str, np.ndarray]:
    """Ratings refitted on ``draws`` resamplings of every series' wins / draws / losses."""
    rng = np.random.default_rng(seed)
    fits: dict[str, list[float]] = {}
    for _ in range(draws):
        resampled = []
        for a, b, w, d, lo in series:
            n = w + d + lo
            counts = rng.multinomial(n, np.array([w, d, lo], float) / n)
            resampled.append((a, b, *(int(c) for c in counts)))
        for name, rating in fit_elo(resampled).items():
            fits.setdefault(name, []).append(rating)
    return {name: np.asarray(v) for name, v in fits.items()}


def rise(points: list[dict], spread: dict[str, np.ndarray]) -> dict[str, list[float]]:
    """The last frozen agent's rating minus the first's and minus the best's (by point
    estimate), each as [mean, 2.5 %, 97.5 %] over the same bootstrap refits (paired, so
    tighter than comparing two intervals)."""
    first, last = points[0]["player"], points[-1]["player"]
    peak = max(points, key=lambda point: point["elo"])["player"]
    out = {}
    for key, other in (("last_minus_first", first), ("last_minus_best", peak)):
        d = spread[last] - spread[other]
        out[key] = [float(np.mean(d)), *(float(x) for x in np.percentile(d, [2.5, 97.5]))]
    return out


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--workdir", type=Path, required=True)
    p.add_argument("--opponents", nargs="+", default=["random", "chaser", "defender"])
    p.add_argument("--matches", type=int, default=16, help="matches per series")
    p.add_argument("--seconds", type=float, default=90.0, help="match length (paper: 90 s)")
    p.add_argument("--reference", nargs="*", default=[], metavar="NAME=SPEC",
                   help="other policies rated on the same scale (e.g. teacher=prior.safetensors)")
    p.add_argument("--bootstrap", type=int, default=200, help="refits for the intervals")
    p.add_argument("--points", type=int, default=0,
                   help="rate this many frozen agents, evenly spaced, the last included (0: all)")
    p.add_argument("--jobs", type=int, default=1, help="processes playing the series")
    args = p.parse_args()
    references = dict(item.split("=", 1) for item in args.reference)
    frozen = frozen_agents(args.workdir)
    if 0 < args.points < len(frozen):
        picks = np.unique(np.linspace(len(frozen) - 1, 0, args.points).round().astype(int))
        frozen = [frozen[i] for i in picks]
    agents = {f"agent@{steps}": str(path) for steps, path in frozen}
    players = {**agents, **references}
    tasks = [(name, spec, opp) for name, spec in players.items() for opp in args.opponents]
    tasks += list((a, a, b) for a, b in combinations(args.opponents, 2))
    series: list[Series] = []
    goal_diff: dict[tuple[str, str], float] = {}
    with ProcessPoolExecutor(max_workers=args.jobs) as pool:
        futures = [pool.submit(measure, spec, opp, args.matches, args.seconds)
                   for _, spec, opp in tasks]
        for (name, _, opp), future in zip(tasks, futures):
            r = future.result()
            series.append((name, opp, r["wins"], r["draws"], r["losses"]))
            goal_diff[(name, opp)] = r["goal_diff"]
            print(name, "vs", opp, {k: r[k] for k in ("goal_diff", "wins", "draws", "losses")},
                  flush=True)
    fit = fit_elo(series)
    spread = bootstrap(series, args.bootstrap)
    points = [{"player": name, "env_steps": int(name.split("@")[1]), "file": agents[name],
               "elo": fit[name], "low": float(np.percentile(spread[name], 2.5)),
               "high": float(np.percentile(spread[name], 97.5)),
               **{f"goal_diff/{o}": goal_diff[(name, o)] for o in args.opponents}}
              for name in agents]
    lines = {name: fit[name] for name in [*args.opponents, *references]}
    change = rise(points, spread)
    with (args.workdir / "curve.csv").open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(points[0]))
        writer.writeheader()
        writer.writerows(points)
    (args.workdir / "curve.json").write_text(json.dumps(
        {"matches": args.matches, "seconds": args.seconds, "series": series,
         "points": points, "ratings": lines, "rise": change}, indent=1))
    plot_rated_snapshots(points, lines, args.workdir / "curve.png")
    for point in points:
        print(f"{point['env_steps']:>9} {point['elo']:7.1f} [{point['low']:.1f}, "
              f"{point['high']:.1f}]")
    print({k: round(v, 1) for k, v in lines.items()})
    for key, (mean, low, high) in change.items():
        print(f"{key}: {mean:+.1f} [{low:+.1f}, {high:+.1f}]")


if __name__ == "__main__":
    main()
