"""Atomic file writes and the clean-up of what an interrupted write left behind.

Every file a long job writes (checkpoints, clips, recordings, reports, exported
policies) goes through ``atomic_path``: the data is written to a temporary file in
the same folder, which ``os.replace`` then moves over the target, so a reader (or a
resumed job) sees either the old file or the new one, never half of one. A process
killed mid-write leaves its temporary behind; ``remove_stale_temporaries`` deletes
those at the next start.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import math
import os
import tempfile
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

import numpy as np

#: Marker in the name of every temporary that ``atomic_path`` creates.
TEMPORARY_MARKER = ".partial-"


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Yields a temporary path next to ``path``; on success ``os.replace`` moves it there.

    The temporary keeps ``path``'s suffix (some writers pick the format from it) and is
    removed if the block raises.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}{TEMPORARY_MARKER}",
                               suffix=path.suffix)
    os.close(fd)
    try:
        yield Path(tmp)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def remove_stale_temporaries(folder: str | os.PathLike[str], recursive: bool = True) -> list[Path]:
    """Deletes temporaries that an interrupted ``atomic_path`` left in ``folder``; returns them.

    Call it when a job (re)starts in its output folder, before it writes anything.
    """
    folder = Path(folder)
    if not folder.is_dir():
        return []
    pattern = f"**/.*{TEMPORARY_MARKER}*" if recursive else f".*{TEMPORARY_MARKER}*"
    removed = [p for p in folder.glob(pattern) if p.is_file()]
    for p in removed:
        p.unlink(missing_ok=True)
    return removed


def jsonable(value: Any, nonfinite_as_null: bool = False) -> Any:
    """``value`` with mappings, tuples, NumPy arrays and NumPy scalars turned into JSON types
    (keys as strings); ``nonfinite_as_null`` writes NaN / inf as null (strict JSON)."""
    if isinstance(value, Mapping):
        return {str(k): jsonable(v, nonfinite_as_null) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v, nonfinite_as_null) for v in value]
    if isinstance(value, np.ndarray):
        return jsonable(value.tolist(), nonfinite_as_null)
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, (np.floating, float)):
        v = float(value)
        return None if nonfinite_as_null and not math.isfinite(v) else v
    return value


def write_json(path: str | os.PathLike[str], value: Any, indent: int = 1) -> Path:
    """Writes ``value`` as JSON to ``path`` atomically (``atomic_path``); returns the path."""
    path = Path(path)
    with atomic_path(path) as tmp:
        tmp.write_text(json.dumps(value, indent=indent))
    return path


def file_sha256(path: str | os.PathLike[str]) -> str:
    """Hex SHA-256 of a file's bytes (which decoder a prior or an evaluation belongs to)."""
    with open(path, "rb") as f:
        return hashlib.file_digest(f, "sha256").hexdigest()
