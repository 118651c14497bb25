"""Shared test configuration: headless rendering, memory returned after each module.

Rendering uses the package's own GL backend choice (``football_env.gl.choose_backend``,
made when ``football_env`` is imported here, before mujoco): a test that renders takes the
``offscreen`` fixture and is skipped, with the reason, where no backend can make a frame.
The development mocap clips are reached through ``$HUMANOID_FOOTBALL_MOCAP`` only
(``tests/stage1/conftest.py``); tests that need them skip without it."""

import ctypes
import gc
import sys

import pytest

import football_env  # noqa: F401 - chooses the GL backend before any test imports mujoco
from football_env.gl import rendering_problem


@pytest.fixture(scope="session")
def offscreen() -> None:
    """Skips the test where no offscreen OpenGL frame can be rendered (the reason says why
    and how to fix it: ``football_env.gl``)."""
    problem = rendering_problem()
    if problem is not None:
        pytest.skip(f"no offscreen rendering here: {problem}")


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
