"""Marks private resume files as written by this user, so a job never unpickles a stranger's.

Some resume formats unpickle when loaded (Stage 1's SB3 ``.zip`` checkpoints: ``PPO.load``),
so a copied folder could run code. Such a file is written with :func:`signed_write` and read
only after :func:`check_signature`: an HMAC-SHA256 of its bytes under a key private to the
user (``resume.key`` in the user's data folder, mode 0600, made on first use; or the file
``$HUMANOID_FOOTBALL_RESUME_KEY`` names) sits beside it in ``<file>.sig``. A file copied from
someone else, or edited, has no valid signature and is refused before it is opened. Jobs
spread over several machines (a Ray cluster) need one key: point ``$HUMANOID_FOOTBALL_RESUME_KEY``
at a key file every machine reads.
"""

from __future__ import annotations

import contextlib
import hashlib
import hmac
import json
import os
import secrets
from collections.abc import Iterator
from pathlib import Path

from baselines.common.files import atomic_path, read_json

#: Environment variable naming the key file (default: ``resume.key`` in the user data folder).
KEY_ENV = "HUMANOID_FOOTBALL_RESUME_KEY"


def key_path() -> Path:
    """Where this user's resume key lives."""
    if os.environ.get(KEY_ENV):
        return Path(os.environ[KEY_ENV])
    try:
        import platformdirs
    except ModuleNotFoundError:
        return Path.home() / ".cache" / "humanoid-football" / "resume.key"
    return Path(platformdirs.user_data_dir("humanoid-football")) / "resume.key"


def _key() -> bytes:
    path = key_path()
    if not path.exists():
        path.parent.mkdir(parents=True, exist_ok=True)
        with contextlib.suppress(FileExistsError):  # another process made it first
            fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
            with os.fdopen(fd, "w") as f:
                f.write(secrets.token_hex(32))
    return bytes.fromhex(path.read_text().strip())


def _digest(path: Path, key: bytes) -> str:
    mac = hmac.new(key, digestmod=hashlib.sha256)
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            mac.update(block)
    return mac.hexdigest()


def _signature_file(path: Path) -> Path:
    return path.with_name(path.name + ".sig")


@contextlib.contextmanager
def signed_write(path: str | os.PathLike[str]) -> Iterator[Path]:
    """``atomic_path(path)`` that also signs what was written. The signature file lists the
    new file's and the current file's digests before the new file replaces the old one, so
    a kill at any moment leaves a file that :func:`check_signature` accepts."""
    path = Path(path)
    key = _key()
    with atomic_path(path) as tmp:
        yield tmp
        digests = [_digest(tmp, key)]
        if path.exists():
            digests.append(_digest(path, key))
        with atomic_path(_signature_file(path)) as sig:
            sig.write_text(json.dumps({"hmac_sha256": digests}))


def check_signature(path: str | os.PathLike[str], hint: str = "") -> None:
    """Returns when ``path`` was written by :func:`signed_write` under this user's key;
    else a ``ValueError`` naming the file (and ``hint``: what to do instead)."""
    path = Path(path)
    sig = _signature_file(path)
    try:
        digests = read_json(sig, 1 << 16, "signature file")["hmac_sha256"]
        valid = any(hmac.compare_digest(_digest(path, _key()), str(d)) for d in digests)
    except (ValueError, KeyError, TypeError):
        valid = False
    if not valid:
        raise ValueError(f"{path}: not signed by this user's key ({key_path()}): a private "
                         f"resume file that loading would unpickle, refused{hint}")
