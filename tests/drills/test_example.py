"""The SB3 example's smoke mode trains, checkpoints and evaluates (CI smoke test)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]


def test_train_drill_sb3_smoke(tmp_path):
    out = subprocess.run(
        [sys.executable, str(REPO / "examples" / "train_drill_sb3.py"), "--smoke",
         "--env", "HumanoidFollow-v0", "--out", str(tmp_path)],
        capture_output=True, text=True, timeout=120, cwd=REPO,
    )
    assert out.returncode == 0, out.stderr[-2000:]
    assert (tmp_path / "model.zip").stat().st_size > 0
    assert not list(tmp_path.glob("*.tmp"))  # checkpoints are renamed into place
    assert "trained ppo on HumanoidFollow-v0: 2048 steps" in out.stdout
    assert "eval trained  over 1 episode(s): return" in out.stdout
    assert "eval random   over 1 episode(s): return" in out.stdout and "fitness" in out.stdout
