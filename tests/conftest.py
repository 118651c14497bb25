"""Shared test configuration: headless rendering, memory returned after each module.

The development mocap clips are reached through ``$HUMANOID_FOOTBALL_MOCAP`` only
(``tests/stage1/conftest.py``); tests that need them skip without it."""

import ctypes
import gc
import os
import sys

import pytest

os.environ.setdefault("MUJOCO_GL", "osmesa")
os.environ.setdefault("PYOPENGL_PLATFORM", "osmesa")


@pytest.fixture(autouse=True, scope="module")
def _return_freed_memory():
    """After each test module, collect garbage and hand freed heap pages back to the OS
    (glibc keeps them otherwise), so one process's peak stays that of its heaviest module
    rather than the sum of all (README: the suite stays under 2 GB per process)."""
    yield
    gc.collect()
    if sys.platform.startswith("linux"):
        try:
            ctypes.CDLL("libc.so.6").malloc_trim(0)
        except OSError:  # not glibc
            pass
