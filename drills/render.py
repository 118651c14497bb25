"""Drill frames: football's broadcast camera plus visual-only markers (targets, traces).

Markers are drawn into the renderer's ``MjvScene`` after ``update_scene`` with
``mujoco.mjv_initGeom`` (the offscreen renderer) or into the passive viewer's
``user_scn`` ("human"), so the compiled model carries no drill-specific geometry.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from football_env.render import MatchRenderer

RED = (0.9, 0.1, 0.1, 0.8)
BLUE = (0.1, 0.3, 0.9, 0.6)


@dataclass(frozen=True)
class Marker:
    """A visual sphere at ``pos`` (world, m) of ``radius`` (m) and ``rgba``."""

    pos: tuple[float, float, float]
    radius: float
    rgba: tuple[float, float, float, float]


def draw_markers(scn: mujoco.MjvScene, markers: list[Marker]) -> None:
    """Appends the markers to ``scn`` (silently stops when the scene's geom buffer is full)."""
    for marker in markers:
        if scn.ngeom >= scn.maxgeom:
            return
        mujoco.mjv_initGeom(
            scn.geoms[scn.ngeom], int(mujoco.mjtGeom.mjGEOM_SPHERE),
            np.array([marker.radius, 0.0, 0.0]), np.asarray(marker.pos, dtype=np.float64),
            np.eye(3).ravel(), np.asarray(marker.rgba, dtype=np.float32),
        )
        scn.ngeom += 1


class _MarkedRenderer:
    """A ``mujoco.Renderer`` stand-in that draws the owner's markers just before rendering."""

    def __init__(self, renderer: mujoco.Renderer, owner: DrillRenderer):
        self.inner, self.owner = renderer, owner

    @property
    def scene(self) -> mujoco.MjvScene:
        return self.inner.scene

    def update_scene(self, *args, **kwargs) -> None:
        self.inner.update_scene(*args, **kwargs)

    def render(self) -> np.ndarray:
        draw_markers(self.inner.scene, self.owner.markers)
        return self.inner.render()

    def close(self) -> None:
        self.inner.close()


class DrillRenderer(MatchRenderer):
    """``MatchRenderer`` whose frames also show the drill's markers.

    The offscreen renderer ``MatchRenderer`` creates is wrapped (through the
    ``_renderer`` property) so markers are added after its ``update_scene``; camera,
    software-rendering settings and errors stay football's.
    """

    markers: list[Marker] = []

    @property
    def _renderer(self):
        return self._marked

    @_renderer.setter
    def _renderer(self, renderer) -> None:
        self._marked = None if renderer is None else _MarkedRenderer(renderer, self)

    def render(self, data: mujoco.MjData, target: np.ndarray, half_length: float,
               markers: list[Marker] | None = None):
        self.markers = list(markers or [])
        if self.mode != "rgb_array" and self._viewer is not None:
            self._viewer.user_scn.ngeom = 0
            draw_markers(self._viewer.user_scn, self.markers)
        return super().render(data, target, half_length)
