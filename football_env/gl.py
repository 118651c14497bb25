"""Which OpenGL backend MuJoCo renders with, chosen once for the whole package.

MuJoCo fixes its backend (``MUJOCO_GL``) when ``mujoco`` is first imported, so
``choose_backend`` runs at the top of ``football_env/__init__.py`` and of ``baselines`` and
``drills``, before any of them imports mujoco: on a headless Linux machine it picks OSMesa
or EGL, whichever library is installed, unless the user set ``MUJOCO_GL``. Every renderer
of the package (match and drill frames, Stage 1 videos, recording replays) opens its GL
context through ``open_renderer``, which turns every way of having no GL (``MUJOCO_GL``
``=disable``, a missing OSMesa or EGL library, no display) into one ``RenderingUnavailable``
line naming the fix, so a command can play on and report without a video.
This module imports nothing heavy (no mujoco, no PyOpenGL) at import time.
"""

from __future__ import annotations

import functools
import os
import sys
from ctypes.util import find_library
from typing import Any

#: ``MUJOCO_GL`` values with which mujoco creates no GL context at all.
DISABLED = ("disable", "disabled", "off", "false", "0")
#: Offscreen backends and the shared library each needs.
OFFSCREEN_LIBRARIES = {"osmesa": "OSMesa", "egl": "EGL"}
#: The fix for a headless machine without offscreen GL (Debian / Ubuntu package names).
INSTALL_HINT = ("apt-get install libosmesa6 (CPU rendering), or libegl1 with MUJOCO_GL=egl "
                "(GPU or Mesa's llvmpipe)")


class RenderingUnavailable(RuntimeError):
    """No OpenGL context can be made here; the message (one line) says why and what to do."""


def backend() -> str | None:
    """``MUJOCO_GL`` as mujoco reads it (lower case, stripped), None when unset or empty."""
    return os.environ.get("MUJOCO_GL", "").lower().strip() or None


def has_display() -> bool:
    """True where GLFW can open windows: not Linux, or ``DISPLAY`` / ``WAYLAND_DISPLAY`` set."""
    if not sys.platform.startswith("linux"):
        return True
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def choose_backend() -> str | None:
    """Sets ``MUJOCO_GL`` (and ``PYOPENGL_PLATFORM``) to ``osmesa`` or ``egl``, whichever
    library is installed, on a headless Linux machine where the user did not choose
    ``MUJOCO_GL``; returns the backend in effect (None: mujoco's default, GLFW). Does
    nothing once mujoco has fixed its backend (mujoco imported first)."""
    if ("MUJOCO_GL" in os.environ or has_display()
            or "mujoco.rendering.classic.gl_context" in sys.modules):
        return backend()
    for name, library in OFFSCREEN_LIBRARIES.items():
        if find_library(library):
            os.environ["MUJOCO_GL"] = name
            os.environ.setdefault("PYOPENGL_PLATFORM", name)
            break
    return backend()


def offscreen_problem() -> str | None:
    """Why no offscreen GL context can be made here, found without touching GL (one line
    with the fix), or None where one may be."""
    gl = backend()
    if gl in DISABLED:
        return (f"rendering is disabled (MUJOCO_GL={os.environ['MUJOCO_GL']}); unset it, or set "
                "MUJOCO_GL=egl or osmesa, to render")
    if gl in OFFSCREEN_LIBRARIES:
        library = OFFSCREEN_LIBRARIES[gl]
        if find_library(library) is None:
            return f"MUJOCO_GL={gl} but lib{library} is not installed: {INSTALL_HINT}"
        return None
    if not has_display():
        if gl is None:
            return f"no display and no offscreen OpenGL library (OSMesa or EGL): {INSTALL_HINT}"
        return (f"MUJOCO_GL={gl} needs a display (DISPLAY is not set): headless, set "
                f"MUJOCO_GL=egl or osmesa ({INSTALL_HINT})")
    return None


def viewer_problem() -> str | None:
    """Why ``render_mode="human"`` (MuJoCo's interactive viewer, GLFW) cannot open a window
    here, or None. Checked before GLFW is touched: without a display it ends the process."""
    gl = backend()
    if gl is not None and gl not in ("glfw", "glx", "enable", "enabled", "on", "true", "1"):
        return (f"render_mode='human' opens a window, which MUJOCO_GL={gl} cannot; "
                "use render_mode='rgb_array' headless")
    if not has_display():
        return ("render_mode='human' needs a display (DISPLAY is not set); "
                "use render_mode='rgb_array' headless")
    return None


def _first_line(error: BaseException) -> str:
    text = str(error).strip().splitlines()
    return f"{type(error).__name__}: {text[0] if text else ''}".rstrip(": ")


def open_renderer(model: Any, height: int, width: int) -> Any:
    """``mujoco.Renderer(model, height, width)``, or ``RenderingUnavailable`` (one line with the
    fix) where no GL context can be made: ``MUJOCO_GL=disable`` (mujoco 4.2 raises
    ``AttributeError`` then), a backend whose library is missing (PyOpenGL's
    ``NullFunctionError``), GLFW without a display (``mujoco.FatalError``)."""
    problem = offscreen_problem()
    if problem is not None:
        raise RenderingUnavailable(problem)
    import mujoco

    try:
        return mujoco.Renderer(model, height, width)
    except ValueError:  # a frame larger than the model's offscreen buffer: the caller's bug
        raise
    except Exception as error:  # noqa: BLE001 - each GL stack fails in its own way
        raise RenderingUnavailable(
            f"offscreen rendering failed with MUJOCO_GL={backend() or 'unset'} "
            f"({_first_line(error)}): {INSTALL_HINT}") from error


@functools.lru_cache(maxsize=1)
def rendering_problem() -> str | None:
    """None where a (tiny) offscreen frame renders in this process, else why not (one line).
    Cached: the backend is fixed for the process once mujoco is imported."""
    import mujoco

    model = mujoco.MjModel.from_xml_string(
        "<mujoco><worldbody><geom size='1'/></worldbody></mujoco>")
    try:
        renderer = open_renderer(model, 8, 8)
    except RenderingUnavailable as error:
        return str(error)
    try:
        renderer.render()
    except Exception as error:  # noqa: BLE001
        return f"offscreen rendering failed ({_first_line(error)}): {INSTALL_HINT}"
    finally:
        renderer.close()
    return None
