"""The mocap path of the Stage 1 commands (atomic writes live in ``baselines.common.files``)."""

from __future__ import annotations

import os
from pathlib import Path

#: Environment variable naming the folder of CMU ASF/AMC files.
MOCAP_ENV = "HUMANOID_FOOTBALL_MOCAP"


def default_mocap_dir() -> Path | None:
    """``$HUMANOID_FOOTBALL_MOCAP``, else ``../shared/mocap/cmu`` beside the repo if present."""
    env = os.environ.get(MOCAP_ENV)
    if env:
        return Path(env)
    repo = Path(__file__).resolve().parents[2]
    candidate = repo.parent / "shared" / "mocap" / "cmu"
    return candidate if candidate.is_dir() else None
