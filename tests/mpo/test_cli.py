"""End-to-end CLI run (slow: a couple of thousand Pendulum steps)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from baselines.mpo.cli import main


@pytest.mark.slow
def test_cli_smoke_writes_checkpoint_and_resumes(tmp_path: Path) -> None:
    args = ["--smoke", "--no-progress", "--checkpoint-dir", str(tmp_path), "--lstm"]
    assert np.isfinite(main(args))
    assert (tmp_path / "checkpoint.pt").exists()
    assert np.isfinite(main(args))  # Resumes at 2000 steps: nothing left to do, still evaluates.
