"""Runs loaders on crafted files in a child process whose memory may grow by a stated cap.

``run_capped`` imports ``setup`` in a fresh interpreter, then evaluates each case's
expression with the address space (``RLIMIT_AS``) limited to what the process had before the
case plus ``cap_mb``: a loader that allocates what a crafted file asks for dies with a
``MemoryError`` (reported as such) instead of taking the machine.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

#: Memory (MiB) a loader may add while it reads a crafted file.
CAP_MB = 256
ROOT = Path(__file__).resolve().parents[2]

_CHILD = '''
import json, resource, sys
{setup}
def vm():
    with open("/proc/self/status") as f:
        return next(int(line.split()[1]) * 1024 for line in f if line.startswith("VmSize:"))
out = {{}}
for name, expr in json.loads(sys.argv[1]).items():
    limit = vm() + ({cap_mb} << 20)
    resource.setrlimit(resource.RLIMIT_AS, (limit, resource.RLIM_INFINITY))
    try:
        eval(expr)
        out[name] = "ok"
    except BaseException as error:
        out[name] = f"{{type(error).__name__}}: {{error}}"
    resource.setrlimit(resource.RLIMIT_AS, (resource.RLIM_INFINITY, resource.RLIM_INFINITY))
print("RESULTS" + json.dumps(out))
'''


def run_capped(cases: dict[str, str], setup: str, cap_mb: int = CAP_MB,
               timeout: float = 300) -> dict[str, str]:
    """{case: "ok" or "<ErrorType>: <message>"} of evaluating each expression under the cap."""
    env = {**os.environ, "PYTHONPATH": str(ROOT), "MALLOC_ARENA_MAX": "2",
           "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
    done = subprocess.run([sys.executable, "-c", _CHILD.format(setup=setup, cap_mb=cap_mb),
                           json.dumps(cases)], capture_output=True, text=True, env=env,
                          timeout=timeout, cwd=ROOT)
    lines = [ln for ln in done.stdout.splitlines() if ln.startswith("RESULTS")]
    assert done.returncode == 0 and lines, done.stderr[-3000:]
    return json.loads(lines[-1][len("RESULTS"):])


def one_line_error(result: str, path: Path | str, *problems: str) -> None:
    """``result`` is a single-line ``ValueError`` naming ``path`` and each of ``problems``."""
    assert result.startswith(f"ValueError: {path}"), result
    assert "\n" not in result, result
    for problem in problems:
        assert problem in result, result


def all_one_line_errors(results: dict[str, str],
                        expected: dict[str, tuple[Path | str, str]]) -> None:
    """Every case's result is its one-line error (``expected[case]``: file, problem); all
    failures reported at once."""
    failures = []
    for case, (path, problem) in expected.items():
        try:
            one_line_error(results[case], path, problem)
        except AssertionError as error:
            failures.append(f"{case}: {error}")
    assert not failures, "\n".join(failures)


def tree(folder: Path) -> dict[str, tuple[int, int]]:
    """(size, mtime_ns) of every file under ``folder`` (links not followed)."""
    return {str(p.relative_to(folder)): (p.lstat().st_size, p.lstat().st_mtime_ns)
            for p in sorted(folder.rglob("*"))}
