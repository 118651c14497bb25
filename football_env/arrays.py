"""MuJoCo arrays of several matches on one leading axis, for batched observations and rewards.

``ObservationBuilder.build_batch`` and ``RewardChannels.compute_batch`` read the state of M
matches (replicas of one compiled scene) from these (M, ...) stacks in one NumPy pass over
all players of all matches; a single match is the case M = 1, read through views without
copies, so one code path serves the single env and ``football_env.vector``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

#: The ``MjData`` fields observations and rewards read.
FIELDS = ("qpos", "qvel", "act", "xpos", "xmat", "cvel", "geom_xpos", "sensordata")


def stack_rows(items: Sequence[np.ndarray]) -> np.ndarray:
    """``np.stack(items)``; a view of the only item when there is one (the single env)."""
    return items[0][None] if len(items) == 1 else np.stack(items)


@dataclass(frozen=True)
class MatchArrays:
    """``FIELDS`` of M matches' ``MjData``, each (M, ...)."""

    qpos: np.ndarray
    qvel: np.ndarray
    act: np.ndarray
    xpos: np.ndarray
    xmat: np.ndarray
    cvel: np.ndarray
    geom_xpos: np.ndarray
    sensordata: np.ndarray

    @classmethod
    def of(cls, datas: Sequence[mujoco.MjData]) -> MatchArrays:
        """Stacks the matches' fields (copies); one match gives views of its own arrays."""
        if len(datas) == 1:
            d = datas[0]
            return cls(*(getattr(d, f)[None] for f in FIELDS))
        return cls(*(np.stack([getattr(d, f) for d in datas]) for f in FIELDS))

    def take(self, rows: np.ndarray) -> MatchArrays:
        """The matches ``rows`` (all of them: the same arrays)."""
        if len(rows) == len(self):
            return self
        return MatchArrays(*(getattr(self, f)[rows] for f in FIELDS))

    def update(self, rows: np.ndarray, other: MatchArrays) -> None:
        """Overwrites matches ``rows`` with ``other``'s (stacked copies only)."""
        for f in FIELDS:
            getattr(self, f)[rows] = getattr(other, f)

    def __len__(self) -> int:
        return len(self.qpos)
