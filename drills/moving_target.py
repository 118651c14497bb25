"""The moving target shared by the follow and dribble drills (Table "Training drills").

The target moves on the ground at a fixed velocity whose heading (uniform) and speed
(uniform in ``target_speed``) are drawn at reset. Its whole path over the episode stays
inside the field shrunk by ``field_margin``: the start is uniform over the positions that
allow it, and a path too long for the field (small sampled pitches) is slowed down along
its heading until it fits. The agent observes the target now and at ``future_steps``
control steps ahead, egocentrically, "so that the agent can anticipate"; the K future
points are flattened row by row into one (3K,) vector (x1, y1, z1, x2, ...), the 1-d
layout Stable-Baselines3 expects.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from drills.base import DrillEnv
from drills.config import MovingTargetConfig
from drills.render import BLUE, RED, Marker


def sample_path(rng: np.random.Generator, speed: tuple[float, float], duration: float,
                room: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Start (2,) and velocity (2,) of a straight ``duration``-second path in ``[-room, room]``."""
    heading = rng.uniform(-np.pi, np.pi)
    velocity = rng.uniform(*speed) * np.array([np.cos(heading), np.sin(heading)])
    travel = velocity * duration
    with np.errstate(divide="ignore"):
        fit = np.min(np.where(travel != 0, 2 * room / np.abs(travel), np.inf))
    if fit < 1.0:
        velocity, travel = velocity * fit, travel * fit
    low = -room + np.maximum(0.0, -travel)
    high = room - np.maximum(0.0, travel)
    return rng.uniform(low, np.maximum(low, high)), velocity


class MovingTargetDrill(DrillEnv):
    """Base of follow and dribble: a target path, its observations and markers."""

    config_class: ClassVar[type[MovingTargetConfig]] = MovingTargetConfig
    task_state = ("target_start", "target_velocity")

    def _setup(self) -> None:
        self.future_steps = np.asarray(self.config.future_steps, dtype=np.int64)
        self.target_start = np.zeros(2)
        self.target_velocity = np.zeros(2)

    def target_position(self, step: int | np.ndarray | None = None) -> np.ndarray:
        """World xy of the target after ``step`` control steps (default: now)."""
        step = self.step_count if step is None else step
        t = np.asarray(step, dtype=float)[..., None] * self.config.control_timestep
        return self.target_start + t * self.target_velocity

    def _sample_target(self, rng: np.random.Generator) -> np.ndarray:
        """Draws the path; returns its start."""
        self.target_start, self.target_velocity = sample_path(
            rng, self.config.target_speed, self.config.time_limit, self.field_room())
        return self.target_start

    def _context(self) -> dict[str, np.ndarray]:
        return {
            "target_ego_position": self.egocentric(self.target_position())[0],
            "target_future_ego_positions": self.egocentric(
                self.target_position(self.step_count + self.future_steps)).ravel(),
        }

    def _info(self) -> dict:
        return {"target_position": self.target_position(),
                "target_velocity": self.target_velocity.copy()}

    def _markers(self) -> list[Marker]:
        x, y = self.target_position()
        trace = [Marker((float(px), float(py), 0.05), 0.1, BLUE)
                 for px, py in self.target_position(self.step_count + self.future_steps)]
        return [Marker((float(x), float(y), 0.05), 0.35, RED), *trace]
