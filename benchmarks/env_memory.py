"""Memory of one football env per team size: RSS before and after building it (and after
100 random steps), in a fresh interpreter per team size; MuJoCo's arena beside it.

    python benchmarks/env_memory.py [--team-sizes 1 2 5 11]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys

_CHILD = """
import json, resource, sys
import numpy as np

def rss_mb():
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * 4096 / 2**20

import football_env
before = rss_mb()
env = football_env.parallel_env(team_size={team_size}, time_limit=1e6)
env.reset(seed=0)
built = rss_mb()
rng = np.random.default_rng(0)
for _ in range(100):
    env.step({{a: rng.uniform(-1, 1, 56) for a in env.agents}})
stepped = rss_mb()
model, data = env.game.scene.model, env.game.scene.data
print(json.dumps({{"team_size": {team_size}, "rss_delta_mb": stepped - before,
                  "build_delta_mb": built - before, "arena_mb": model.narena / 2**20,
                  "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
                  "arena_used_mb": data.maxuse_arena / 2**20,
                  "warnings": int(sum(w.number for w in data.warning))}}))
"""


def measure(team_size: int) -> dict:
    out = subprocess.run([sys.executable, "-c", _CHILD.format(team_size=team_size)],
                         capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(argv: list[str] | None = None) -> list[dict]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--team-sizes", type=int, nargs="+", default=[1, 2, 5, 11],
                        help="team sizes to measure (default: 1 2 5 11)")
    args = parser.parse_args(argv)
    rows = [measure(n) for n in args.team_sizes]
    print("| team size | RSS delta (MB) | of which at build | MuJoCo arena (MB) | arena used "
          "(MB) | peak RSS (MB) |")
    print("| ---: | ---: | ---: | ---: | ---: | ---: |")
    for r in rows:
        print(f"| {r['team_size']}v{r['team_size']} | {r['rss_delta_mb']:.0f} | "
              f"{r['build_delta_mb']:.0f} | {r['arena_mb']:.0f} | {r['arena_used_mb']:.1f} | "
              f"{r['peak_rss_mb']:.0f} |")
    return rows


if __name__ == "__main__":
    main()
