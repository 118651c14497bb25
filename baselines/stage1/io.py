"""Small file helpers shared by the Stage 1 commands: atomic writes and the mocap path."""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path

#: Environment variable naming the folder of CMU ASF/AMC files.
MOCAP_ENV = "HUMANOID_FOOTBALL_MOCAP"


@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yields a temporary path next to ``path``; on success ``os.replace`` moves it there."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=path.suffix)
    os.close(fd)
    try:
        yield Path(tmp)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def default_mocap_dir() -> Path | None:
    """``$HUMANOID_FOOTBALL_MOCAP``, else ``../shared/mocap/cmu`` beside the repo if present."""
    env = os.environ.get(MOCAP_ENV)
    if env:
        return Path(env)
    repo = Path(__file__).resolve().parents[2]
    candidate = repo.parent / "shared" / "mocap" / "cmu"
    return candidate if candidate.is_dir() else None
