"""Checks on user input shared by every environment of the suite."""

from __future__ import annotations

import numpy as np


def check_action(agent: str, action, size: int) -> np.ndarray:
    """Returns ``action`` as a float64 (size,) array clipped to [-1, 1] (the documented
    treatment of out-of-range actions), or raises a ``ValueError`` naming the problem.
    """
    try:
        array = np.asarray(action, dtype=np.float64)
    except (TypeError, ValueError) as error:
        raise ValueError(f"action for {agent!r} must be numeric, got {action!r}") from error
    if array.shape != (size,):
        raise ValueError(f"action for {agent!r} must have shape ({size},), got {array.shape}")
    if not np.isfinite(array).all():
        raise ValueError(f"action for {agent!r} contains NaN or inf: {array}")
    return np.clip(array, -1.0, 1.0)
