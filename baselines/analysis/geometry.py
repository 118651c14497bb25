"""Pitch geometry shared by the statistics, pitch control and plots."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from baselines.analysis.recording import Recording


@dataclass(frozen=True)
class PitchGrid:
    """Cell centres covering the pitch; ``points`` is (G, 2), row-major over (ny, nx)."""

    length: float
    width: float
    nx: int
    ny: int

    @property
    def xs(self) -> np.ndarray:
        return (np.arange(self.nx) + 0.5) / self.nx * self.length - self.length / 2

    @property
    def ys(self) -> np.ndarray:
        return (np.arange(self.ny) + 0.5) / self.ny * self.width - self.width / 2

    @property
    def points(self) -> np.ndarray:
        gx, gy = np.meshgrid(self.xs, self.ys)
        return np.stack([gx.ravel(), gy.ravel()], axis=-1)

    @property
    def cell_area(self) -> float:
        return self.length * self.width / (self.nx * self.ny)

    def as_image(self, values: np.ndarray) -> np.ndarray:
        """Reshape (G,) values to (ny, nx)."""
        return np.asarray(values).reshape(self.ny, self.nx)


def pitch_grid(length: float, width: float, nx: int = 48) -> PitchGrid:
    """A grid of about square cells, ``nx`` along the pitch (even, so no centre on x = 0)."""
    ny = max(2, int(round(nx * width / length / 2)) * 2)
    return PitchGrid(float(length), float(width), nx, ny)


def grid_for(rec: Recording, step: int = 0, nx: int = 48) -> PitchGrid:
    pitch = rec.pitch[step]
    return pitch_grid(float(pitch[0]), float(pitch[1]), nx)


def goal_centre(length: float, attack_sign: float) -> np.ndarray:
    """Centre of the goal mouth attacked by a team with ``attack_sign`` (+1 attacks +x)."""
    return np.array([attack_sign * length / 2, 0.0])


def ball_distances(rec: Recording) -> np.ndarray:
    """(T, n) horizontal distance from each player's root to the ball."""
    delta = np.asarray(rec.player_pos, np.float64)[:, :, :2] - np.asarray(rec.ball_pos)[:, None, :2]
    return np.linalg.norm(delta, axis=-1)


def horizontal_speed(vel: np.ndarray) -> np.ndarray:
    return np.linalg.norm(np.asarray(vel, np.float64)[..., :2], axis=-1)
