"""Simple scripted policies for recording demonstration matches (not learned agents).

A policy is ``policy(agent, observation, action_space) -> action``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

Policy = Callable[[str, Any, Any], Any]


def random_policy(agent: str, observation: Any, action_space: Any) -> Any:
    """Uniformly random actions (any walker)."""
    return action_space.sample()


def ball_chaser_policy(agent: str, observation: Any, action_space: Any) -> np.ndarray:
    """BoxHead only (actions roll, steer, kick): turn towards the ball, roll at it, kick it
    when within 1 m. Uses the egocentric ``ball_ego_position`` observation."""
    if action_space.shape != (3,):
        raise ValueError("ball_chaser_policy needs the BoxHead walker (3 actions)")
    ball = np.asarray(observation["ball_ego_position"], float).ravel()
    angle = np.arctan2(ball[1], ball[0])  # ego x is the BoxHead's facing direction
    # dm_control's BoxHead: a negative roll command drives it forwards (gear -30) and
    # a positive steer command turns it clockwise (steer axis -z).
    roll = -1.0 if abs(angle) < 0.6 else -0.2
    kick = 1.0 if np.hypot(ball[0], ball[1]) < 1.0 else -1.0
    return np.array([roll, -np.clip(angle, -1.0, 1.0), kick], np.float32)


POLICIES: dict[str, Policy] = {"random": random_policy, "chase": ball_chaser_policy}
