#!/usr/bin/env bash
# A truly fresh venv (no system site-packages) with the core dependencies only: install the
# package from a copy of this checkout (`pip install .`, from the package index), import every
# public module (.ci/import_all.py), play a match headless, and check that each command whose
# extra is missing ends in one line naming the extra instead of a traceback.
# Usage: .ci/core_check.sh [python]
set -euo pipefail
source "$(dirname "$0")/checkout_copy.sh"  # repo, python, work/src
"$python" -m venv "$work/venv"
py="$work/venv/bin/python"
"$py" -m pip install -q "$work/src"
cd "$work"
unset PYTHONPATH HUMANOID_FOOTBALL_MOCAP

"$py" "$repo/.ci/import_all.py"

# The main command without the video extra: played and reported, one line about the video.
for gl in unset disable osmesa egl; do
  if [ "$gl" = unset ]; then out=$(env -u MUJOCO_GL "$py" -m football_env --time-limit 0.3 2>&1)
  else out=$(MUJOCO_GL=$gl "$py" -m football_env --time-limit 0.3 2>&1); fi
  if grep -q Traceback <<<"$out" || ! grep -q "final score" <<<"$out"; then
    echo "python -m football_env with MUJOCO_GL=$gl:"; echo "$out"; exit 1
  fi
done

# Each command of a missing extra: exit status 1 or 2 and one line naming the extra.
one_line() {  # one_line EXTRA COMMAND...
  local extra="$1"; shift
  local out status=0
  out=$("$@" 2>&1) || status=$?
  if [ "$status" = 0 ] || [ "$(printf '%s\n' "$out" | wc -l)" != 1 ] \
      || ! grep -qF "pip install \"humanoid-football[$extra]\"" <<<"$out" \
      || ! grep -qF "pip install -e \".[$extra]\"" <<<"$out"; then
    echo "expected one line naming the $extra extra from: $*"; echo "$out"; exit 1
  fi
  echo "ok     $* -> $out"
}
one_line npmp "$py" -m football_env --team-size 1 --home league_boxhead --away chaser --video ""
one_line train "$py" -m baselines.mpo --smoke
one_line train "$py" -m baselines.stage3 --tiny --workdir "$work/stage3"
one_line train "$py" -m baselines.stage1 all --tiny --workdir "$work/stage1"
one_line train "$py" -m baselines.pipeline all --tiny --workdir "$work/pipeline"
one_line train "$py" "$repo/examples/train_drill_sb3.py" --smoke
"$py" -m baselines.analysis record --out "$work/match.npz" --time-limit 0.3
one_line analysis "$py" -m baselines.analysis report "$work/match.npz" --out "$work/report"
one_line video "$py" -m baselines.analysis video "$work/match.npz" --out "$work/match.mp4"
echo "core check passed"
