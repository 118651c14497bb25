"""Atomic file writes and the clean-up of what an interrupted write left behind.

Every file a long job writes (checkpoints, clips, recordings, reports, exported
policies) goes through ``atomic_path``: the data is written to a temporary file in
the same folder, which ``os.replace`` then moves over the target, so a reader (or a
resumed job) sees either the old file or the new one, never half of one. A process
killed mid-write leaves its temporary behind; ``remove_stale_temporaries`` deletes
those at the next start.

Reading files that may come from someone else (``read_json``, ``check_npz``,
``inside``) follows one rule: sizes are capped before anything is allocated, paths
stay inside their folder, and every problem is one ``ValueError`` line that names the
file (README, "Security and robustness").
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import math
import os
import re
import tempfile
import zipfile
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
    # mkstemp creates the file 0600; give it what open() would (0666 less the umask).
    os.chmod(tmp, 0o666 & ~_umask())
    try:
        yield Path(tmp)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def _umask() -> int:
    """The process umask: from ``/proc/self/status`` where Linux gives it (no change to the
    process), else by setting it and putting it back."""
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except OSError:
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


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


#: Largest JSON file ``read_json`` reads unless told otherwise (bytes).
MAX_JSON_BYTES = 64 << 20
#: Largest JSON state file of a long job (a Stage 3 ``league.json``, whose logs grow).
MAX_STATE_JSON_BYTES = 256 << 20
#: Largest total of the arrays an npz may declare for ``check_npz`` unless told otherwise.
MAX_NPZ_BYTES = 2 << 30
#: A plain file name: letters, digits, ``_ - . +``, not starting with a dot.
_PLAIN_NAME = re.compile(r"[A-Za-z0-9_+-][A-Za-z0-9_.+-]{0,199}")


def parse_json(text: str | bytes, where: str | os.PathLike[str], what: str = "JSON file") -> Any:
    """The JSON value of ``text`` (read from ``where``); a ``ValueError`` naming ``where`` when
    it is not UTF-8 JSON (truncated, malformed) or nested too deep."""
    try:
        return json.loads(text)
    except (UnicodeDecodeError, json.JSONDecodeError) as error:
        raise ValueError(f"{where}: not a readable {what} ({type(error).__name__}: "
                         f"{error})") from None
    except RecursionError:
        raise ValueError(f"{where}: {what} is nested too deeply to read") from None


def read_json(path: str | os.PathLike[str], max_bytes: int = MAX_JSON_BYTES,
              what: str = "JSON file") -> Any:
    """The JSON value in ``path``; a ``ValueError`` naming the file when it is missing,
    larger than ``max_bytes``, not UTF-8 JSON (truncated, malformed) or nested too deep."""
    path = Path(path)
    try:
        size = path.stat().st_size
        if size > max_bytes:
            raise ValueError(f"{path}: {what} of {size} bytes is larger than the "
                             f"{max_bytes}-byte limit")
        data = path.read_bytes()
    except FileNotFoundError:
        raise ValueError(f"{path}: {what} not found") from None
    except OSError as error:
        raise ValueError(f"{path}: not a readable {what} ({type(error).__name__}: "
                         f"{error})") from None
    return parse_json(data, path, what)


@contextlib.contextmanager
def reading(path: str | os.PathLike[str], what: str) -> Iterator[None]:
    """Turns what goes wrong while interpreting ``path`` (a missing key, a wrong type, a
    bad value) into one ``ValueError`` line naming the file: ``with reading(p, "Stage 3
    state"): ...``. Errors that already name the file pass unchanged."""
    try:
        yield
    except (KeyError, IndexError, TypeError, ValueError, AttributeError, RuntimeError,
            OverflowError, RecursionError) as error:
        if str(path) in str(error):
            raise
        detail = f"key {error} is missing" if isinstance(error, KeyError) else (
            f"{type(error).__name__}: {error}")
        raise ValueError(f"{path}: not a valid {what} ({detail})") from None


def plain_name(name: Any, what: str = "name") -> str:
    """``name`` if it is a plain file name (no folder, no leading dot, at most 200 of
    ``A-Z a-z 0-9 _ - . +``), else a ``ValueError``: names read from a file (clip names,
    agent files) become paths, and must not lead out of their folder."""
    if not isinstance(name, str) or not _PLAIN_NAME.fullmatch(name):
        raise ValueError(f"{what} {name!r} is not a plain file name (letters, digits, "
                         "'_-.+', not starting with '.', no folders)")
    return name


def inside(folder: str | os.PathLike[str], relative: Any, what: str = "path") -> Path:
    """``folder / relative`` when ``relative`` is a relative path that stays inside
    ``folder`` once resolved (links included); a ``ValueError`` naming ``what`` otherwise
    (absolute paths, ``..``, links out)."""
    if not isinstance(relative, str) or not relative or "\x00" in relative:
        raise ValueError(f"{what} {relative!r} must be a non-empty relative path")
    if Path(relative).is_absolute():
        raise ValueError(f"{what} {relative!r} is absolute; only paths inside "
                         f"{folder} are accepted")
    root = Path(folder).resolve()
    target = (root / relative).resolve()
    if target == root or root not in target.parents:
        raise ValueError(f"{what} {relative!r} leads outside {folder}")
    return Path(folder) / relative


def check_npz(path: str | os.PathLike[str], max_bytes: int = MAX_NPZ_BYTES,
              what: str = "npz file") -> dict[str, tuple[tuple[int, ...], np.dtype]]:
    """The (shape, dtype) each array of the npz ``path`` declares, read from the headers
    only (nothing is decompressed beyond them); a ``ValueError`` naming the file when it
    is not an npz, an array is not plain numbers / strings (object arrays, pickles), or
    the arrays would take more than ``max_bytes`` (a zip bomb) once loaded."""
    path = Path(path)
    arrays: dict[str, tuple[tuple[int, ...], np.dtype]] = {}
    total = 0
    try:
        with zipfile.ZipFile(path) as archive:
            for info in archive.infolist():
                name = info.filename.removesuffix(".npy")
                with archive.open(info) as member:
                    try:
                        version = np.lib.format.read_magic(member)
                        read = (np.lib.format.read_array_header_1_0 if version == (1, 0)
                                else np.lib.format.read_array_header_2_0)
                        shape, _, dtype = read(member, max_header_size=10_000)
                    except ValueError as error:
                        raise ValueError(f"{path}: member {info.filename!r} is not an array "
                                         f"({error})") from None
                if dtype.hasobject:
                    raise ValueError(f"{path}: array {name!r} holds Python objects; only "
                                     "numbers and strings are read")
                nbytes = math.prod(shape) * dtype.itemsize
                total += max(nbytes, info.file_size)
                if total > max_bytes:
                    raise ValueError(f"{path}: arrays declare more than the {max_bytes}-byte "
                                     f"limit of a {what} (array {name!r}: shape {shape}, "
                                     f"{nbytes} bytes)")
                arrays[name] = (tuple(shape), dtype)
    except FileNotFoundError:
        raise ValueError(f"{path}: {what} not found") from None
    except (OSError, EOFError, zipfile.BadZipFile, zipfile.LargeZipFile) as error:
        raise ValueError(f"{path}: not a readable {what} ({type(error).__name__}: "
                         f"{error})") from None
    return arrays
