"""Drill frames: football's broadcast camera plus visual-only markers (targets, traces).

Markers are drawn with ``mujoco.mjv_initGeom`` through ``MatchRenderer.render``'s
``decorate`` hook (into the offscreen ``MjvScene`` or the viewer's ``user_scn``), so
the compiled model carries no drill-specific geometry.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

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
