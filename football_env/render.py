"""Rendering: offscreen RGB frames (headless with ``MUJOCO_GL=osmesa`` or ``egl``) and
the interactive MuJoCo viewer for ``render_mode="human"``. Without a usable GL backend both
raise ``football_env.gl.RenderingUnavailable`` (a ``RuntimeError``) with the fix."""

from __future__ import annotations

import os
import time
from collections.abc import Callable

import mujoco
import numpy as np

from football_env.gl import RenderingUnavailable, open_renderer, viewer_problem

RENDER_MODES = ("human", "rgb_array")
#: Substrings of ``GL_RENDERER`` that name a CPU (software) rasteriser.
SOFTWARE_RENDERERS = ("llvmpipe", "softpipe", "swrast", "software")
#: Default frame sizes (width, height): on a GPU, and on a CPU rasteriser (OSMesa, llvmpipe),
#: where 960 x 540 takes seconds per frame.
HARDWARE_SIZE, SOFTWARE_SIZE = (960, 540), (640, 360)
#: Camera elevation (deg) of the broadcast view and the share of the frame kept as margin.
ELEVATION, MARGIN = -35.0, 0.04


def gl_renderer() -> str:
    """``GL_RENDERER`` of the current OpenGL context ("" when it cannot be read)."""
    try:
        from OpenGL import GL

        name = GL.glGetString(GL.GL_RENDERER)
    except Exception:  # noqa: BLE001 - no PyOpenGL, no context, or a platform mismatch
        return ""
    return name.decode(errors="replace") if isinstance(name, bytes) else str(name or "")


def is_software(backend: str | None, renderer: str) -> bool:
    """True for CPU rasterisers: OSMesa, or EGL / GLFW on Mesa's llvmpipe or softpipe."""
    return backend == "osmesa" or any(k in renderer.lower() for k in SOFTWARE_RENDERERS)


def fit_distance(half_length: float, half_width: float, fovy: float, aspect: float,
                 elevation: float = ELEVATION, height: float = 1.5) -> float:
    """The smallest camera distance at which a camera looking at the pitch centre from the
    -y touchline (azimuth 90, ``elevation`` deg) sees the whole arena, both goals and
    ``height`` m above the far corners included (pinhole projection of the corners)."""
    el = np.deg2rad(elevation)
    forward = np.array([0.0, np.cos(el), np.sin(el)])  # towards +y and down
    right = np.array([1.0, 0.0, 0.0])
    up = np.cross(right, forward)
    tan_v = np.tan(np.deg2rad(fovy) / 2) * (1 - MARGIN)
    tan_h = tan_v * aspect
    corners = np.array([(x, y, z) for x in (-half_length, half_length)
                        for y in (-half_width, half_width) for z in (0.0, height)])
    lo, hi = 1.0, 500.0
    for _ in range(40):  # bisection on the distance
        d = 0.5 * (lo + hi)
        rel = corners - (-d * forward)
        depth = rel @ forward
        fits = (depth > 0).all() and (np.abs(rel @ right) <= tan_h * depth).all() and \
            (np.abs(rel @ up) <= tan_v * depth).all()
        lo, hi = (lo, d) if fits else (d, hi)
    return hi


def overlay_scoreboard(frame: np.ndarray, score: tuple[int, int], seconds: float,
                       labels: tuple[str, str] = ("HOME", "AWAY")) -> np.ndarray:
    """Draws "HOME 1 - 0 AWAY  12.3 s" in the top-left corner of an RGB frame (Pillow, which
    imageio brings; the frame is returned unchanged without it)."""
    try:
        from PIL import Image, ImageDraw, ImageFont
    except ImportError:
        return frame
    image = Image.fromarray(frame)
    draw = ImageDraw.Draw(image)
    size = max(10, frame.shape[0] // 24)
    try:
        font = ImageFont.load_default(size=size)
    except TypeError:  # Pillow < 10.1: a fixed bitmap font
        font = ImageFont.load_default()
    minutes, rest = divmod(max(seconds, 0.0), 60.0)
    text = f"{labels[0]} {score[0]} - {score[1]} {labels[1]}   {int(minutes)}:{rest:04.1f}"
    box = draw.textbbox((0, 0), text, font=font)
    pad = size // 3
    draw.rectangle((0, 0, box[2] + 3 * pad, box[3] + 2 * pad), fill=(20, 20, 20))
    draw.text((pad + pad // 2, pad), text, fill=(255, 255, 255), font=font)
    return np.asarray(image)


class MatchRenderer:
    """A broadcast-style camera that follows the ball from the touchline."""

    def __init__(self, model: mujoco.MjModel, mode: str, width: int | None = None,
                 height: int | None = None):
        """``width`` / ``height`` None: ``HARDWARE_SIZE``, or ``SOFTWARE_SIZE`` when the GL
        context turns out to be a software rasteriser."""
        if mode not in RENDER_MODES:
            raise ValueError(f"render_mode must be one of {RENDER_MODES} or None, got {mode!r}")
        self.mode = mode
        self.model = model
        self.auto_size = width is None and height is None
        self.width = HARDWARE_SIZE[0] if width is None else width
        self.height = HARDWARE_SIZE[1] if height is None else height
        self.camera = mujoco.MjvCamera()
        self.camera.type = mujoco.mjtCamera.mjCAMERA_FREE
        self.camera.azimuth = 90.0
        self.camera.elevation = ELEVATION
        self.backend = os.environ.get("MUJOCO_GL")
        # Software rasterisers (OSMesa; EGL or GLFW on Mesa's llvmpipe) render on the CPU:
        # shadows (dm_control asks for 8192^2 shadow maps) and reflections cost ~50x there,
        # so they are switched off. Known once the GL context exists (``gl_renderer``).
        self.software = self.backend == "osmesa"
        self.gl_renderer = ""
        self._renderer: mujoco.Renderer | None = None
        self._viewer = None

    def _aim(self, half_length: float, half_width: float) -> None:
        """Frames the whole arena (both goals) from the -y touchline."""
        fovy = float(self.model.vis.global_.fovy)
        self.camera.lookat[:] = (0.0, 0.0, 0.0)
        self.camera.distance = fit_distance(half_length, half_width, fovy,
                                            self.width / self.height)

    def describe(self) -> str:
        """Which backend renders, e.g. "egl (llvmpipe ..., software: no shadows)"."""
        kind = "software: no shadows or reflections" if self.software else "hardware"
        name = f", {self.gl_renderer}" if self.gl_renderer else ""
        return f"{self.backend or 'default'} ({kind}{name})"

    def render(self, data: mujoco.MjData, half_length: float, half_width: float,
               decorate: Callable[[mujoco.MjvScene], None] | None = None):
        """An (H, W, 3) uint8 frame (rgb_array), or None after drawing the viewer (human).

        ``half_length`` / ``half_width`` are the arena's half extents (framed whole).
        ``decorate(scene)`` may add visual-only geoms (targets, traces) to the
        ``MjvScene`` after it is filled from ``data``.
        """
        self._aim(half_length, half_width)
        if self.mode == "rgb_array":
            if self._renderer is None:
                self._open()
                if self.auto_size and self.software and (self.width, self.height) != \
                        SOFTWARE_SIZE:
                    self.resize(*SOFTWARE_SIZE)
                    self._open()
            self._renderer.update_scene(data, camera=self.camera)
            if self.software:
                flags = self._renderer.scene.flags
                flags[mujoco.mjtRndFlag.mjRND_SHADOW] = 0
                flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = 0
            if decorate is not None:
                decorate(self._renderer.scene)
            return self._renderer.render().copy()
        if self._viewer is None:
            problem = viewer_problem()  # GLFW without a display ends the process
            if problem is not None:
                raise RenderingUnavailable(problem)
            from mujoco import viewer

            self._viewer = viewer.launch_passive(self.model, data)
        self._viewer.cam.lookat[:] = self.camera.lookat
        self._viewer.cam.distance = self.camera.distance
        if decorate is not None:
            self._viewer.user_scn.ngeom = 0
            decorate(self._viewer.user_scn)
        self._viewer.sync()
        return None

    def _open(self) -> None:
        """Creates the offscreen renderer (and GL context) and identifies the rasteriser."""
        visual = self.model.vis.global_
        visual.offwidth = max(visual.offwidth, self.width)
        visual.offheight = max(visual.offheight, self.height)
        self._renderer = open_renderer(self.model, self.height, self.width)
        self.gl_renderer = gl_renderer()
        self.software = is_software(self.backend, self.gl_renderer)

    def resize(self, width: int, height: int) -> None:
        """Renders later frames at ``width`` x ``height`` (the GL context is made again)."""
        if (width, height) != (self.width, self.height) and self._renderer is not None:
            self._renderer.close()
            self._renderer = None
        self.width, self.height = width, height

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
        if self._viewer is not None:
            self._viewer.close()
            # the passive viewer runs in its own thread: let it finish before the
            # model and data it draws can be freed
            deadline = time.monotonic() + 2.0
            while self._viewer.is_running() and time.monotonic() < deadline:
                time.sleep(0.01)
            time.sleep(0.5)  # its GLFW teardown outlives is_running(); exiting earlier crashes
            self._viewer = None
