#!/usr/bin/env bash
# Build the wheel, install it (non-editable) into a fresh venv outside the repository, and
# run the main command and the tests that need no repository files from there.
# Usage: .ci/wheel_check.sh [python]   (uses the given interpreter's site-packages for the
# dependencies: the venv is made with --system-site-packages; nothing is downloaded).
set -euo pipefail
source "$(dirname "$0")/checkout_copy.sh"  # repo, python, work/src
"$python" -m pip wheel "$work/src" --no-deps --no-build-isolation -q -w "$work/dist"
"$python" -m venv --system-site-packages "$work/venv"
"$work/venv/bin/python" -m pip install -q --no-deps --no-index --force-reinstall \
  "$work"/dist/humanoid_football-*.whl

cp -r "$repo/tests" "$work/tests"  # the tests only, not the packages
cd "$work"
unset PYTHONPATH
# MUJOCO_GL as the caller has it (unset: the package's own choice, OSMesa else EGL)
"$work/venv/bin/python" - "$repo" <<'PY'
import sys
from pathlib import Path

import football_env

where = Path(football_env.__file__).resolve()
assert not where.is_relative_to(Path(sys.argv[1])), f"imported from the repository: {where}"
print("installed package:", where.parent)
PY
"$work/venv/bin/python" -m football_env --time-limit 1.5 --video "$work/match.mp4" \
  --width 192 --height 108
test -s "$work/match.mp4"
"$work/venv/bin/python" -m pytest -q -p no:cacheprovider -o markers=slow -m "not slow" \
  tests/football_env/test_bots.py tests/football_env/test_render_and_docs.py \
  tests/wrappers/test_shipped_decoder.py tests/football_env/test_shipped_team.py
echo "wheel check passed"
