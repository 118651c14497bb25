"""Record a few matches and write a behaviour-statistics report (docs/recording.md).

    python examples/analysis_report.py --matches 4 --time-limit 10 --out runs/analysis

Pass your agents as ``policies`` (agent -> ``policy(observation) -> action``, see
``football_env.policies``; here uniform random): the recorder only reads the env, so the
same files and report work for any learner.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import football_env
from baselines.analysis.recorder import RecordingWrapper, play_episode
from baselines.common.commands import one_line_errors

with one_line_errors("examples/analysis_report.py"):  # the analysis extra
    from baselines.analysis.report import write_report


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--matches", type=int, default=4)
    parser.add_argument("--time-limit", type=float, default=10.0)
    parser.add_argument("--out", type=Path, default=Path("runs/analysis"))
    args = parser.parse_args()

    env = RecordingWrapper(football_env.parallel_env(time_limit=args.time_limit),
                           args.out / "recordings",
                           metadata={"teams": {"home": "random_a", "away": "random_b"}})
    try:
        for seed in range(args.matches):
            play_episode(env, seed=seed)
    finally:
        env.close()
    print(write_report(env.paths, args.out / "report"))


if __name__ == "__main__":
    main()
