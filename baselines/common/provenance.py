"""Where a shared file came from: the code version and command recorded in its metadata."""

from __future__ import annotations

import subprocess
import sys
from importlib import metadata
from pathlib import Path


def code_version() -> str:
    """``git describe --always --dirty`` of the source tree, else the installed version."""
    try:
        described = subprocess.run(["git", "describe", "--always", "--dirty"],
                                   capture_output=True, text=True, timeout=10,
                                   cwd=Path(__file__).parent).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        described = ""
    if described:
        return described
    try:
        return f"humanoid-football {metadata.version('humanoid-football')}"
    except metadata.PackageNotFoundError:
        return "unknown"


def command_line(module: str, argv: list[str] | None = None) -> str:
    """The command that is running, as ``python -m module args...``."""
    return " ".join(["python", "-m", module, *(sys.argv[1:] if argv is None else argv)])
