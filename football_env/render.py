"""Rendering: offscreen RGB frames (headless with ``MUJOCO_GL=osmesa`` or ``egl``) and
the interactive MuJoCo viewer for ``render_mode="human"``."""

from __future__ import annotations

import os
import time
from collections.abc import Callable

import mujoco
import numpy as np

RENDER_MODES = ("human", "rgb_array")


class MatchRenderer:
    """A broadcast-style camera that follows the ball from the touchline."""

    def __init__(self, model: mujoco.MjModel, mode: str, width: int = 640, height: int = 480):
        if mode not in RENDER_MODES:
            raise ValueError(f"render_mode must be one of {RENDER_MODES} or None, got {mode!r}")
        self.mode = mode
        self.model = model
        self.width, self.height = width, height
        self.camera = mujoco.MjvCamera()
        self.camera.type = mujoco.mjtCamera.mjCAMERA_FREE
        self.camera.azimuth = 90.0
        self.camera.elevation = -30.0
        # OSMesa renders on the CPU: shadows (dm_control asks for 8192^2 shadow
        # maps) and reflections cost ~50x; they are switched off there.
        self.software = os.environ.get("MUJOCO_GL") == "osmesa"
        self._renderer: mujoco.Renderer | None = None
        self._viewer = None

    def _aim(self, target: np.ndarray, half_length: float) -> None:
        self.camera.lookat[:] = (0.5 * target[0], 0.5 * target[1], 0.5)
        self.camera.distance = 0.9 * half_length + 6.0

    def render(self, data: mujoco.MjData, target: np.ndarray, half_length: float,
               decorate: Callable[[mujoco.MjvScene], None] | None = None):
        """An (H, W, 3) uint8 frame (rgb_array), or None after drawing the viewer (human).

        ``decorate(scene)`` may add visual-only geoms (targets, traces) to the
        ``MjvScene`` after it is filled from ``data``.
        """
        self._aim(target, half_length)
        if self.mode == "rgb_array":
            if self._renderer is None:
                visual = self.model.vis.global_
                visual.offwidth = max(visual.offwidth, self.width)
                visual.offheight = max(visual.offheight, self.height)
                try:
                    self._renderer = mujoco.Renderer(self.model, self.height, self.width)
                except mujoco.FatalError as error:
                    raise RuntimeError(
                        f"offscreen rendering failed ({error}); on a headless machine set "
                        "MUJOCO_GL=osmesa or egl before mujoco is first imported"
                    ) from error
            self._renderer.update_scene(data, camera=self.camera)
            if self.software:
                flags = self._renderer.scene.flags
                flags[mujoco.mjtRndFlag.mjRND_SHADOW] = 0
                flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = 0
            if decorate is not None:
                decorate(self._renderer.scene)
            return self._renderer.render().copy()
        if self._viewer is None:
            from mujoco import viewer

            if os.environ.get("MUJOCO_GL") in ("osmesa", "egl"):
                raise RuntimeError(
                    "render_mode='human' needs a display (MUJOCO_GL is "
                    f"{os.environ['MUJOCO_GL']!r}); use render_mode='rgb_array' headless"
                )

            self._viewer = viewer.launch_passive(self.model, data)
        self._viewer.cam.lookat[:] = self.camera.lookat
        self._viewer.cam.distance = self.camera.distance
        if decorate is not None:
            self._viewer.user_scn.ngeom = 0
            decorate(self._viewer.user_scn)
        self._viewer.sync()
        return None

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
