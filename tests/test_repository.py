"""Repository hygiene: no large file committed outside the package data."""

from __future__ import annotations

import fnmatch
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: Largest tracked file allowed outside ``[tool.setuptools.package-data]``.
MAX_BYTES = 1_000_000


def package_data_patterns() -> list[str]:
    """``[tool.setuptools.package-data]`` of pyproject.toml as repository-relative globs."""
    try:
        import tomllib
    except ModuleNotFoundError:  # Python 3.10
        tomllib = pytest.importorskip("tomli")
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())
    data = config["tool"]["setuptools"]["package-data"]
    return [f"{package.replace('.', '/')}/{glob}" for package, globs in data.items()
            for glob in globs]


def test_no_tracked_file_over_1_mb_outside_package_data():
    if shutil.which("git") is None or not (ROOT / ".git").exists():
        pytest.skip("not a git checkout (tests run from an installed wheel)")
    listed = subprocess.run(["git", "-C", str(ROOT), "ls-files", "-z"], capture_output=True,
                            check=True).stdout.decode().split("\0")
    patterns = package_data_patterns()
    large = {path: (ROOT / path).stat().st_size for path in listed
             if path and (ROOT / path).is_file() and (ROOT / path).stat().st_size > MAX_BYTES}
    outside = {path: size for path, size in large.items()
               if not any(fnmatch.fnmatch(path, pattern) for pattern in patterns)}
    assert not outside, (f"tracked files over {MAX_BYTES} bytes outside the package data "
                         f"(remove them, or ignore them in .gitignore): {outside}")
