"""Placed states for drill tests."""

from __future__ import annotations

import mujoco
import numpy as np

ZERO = np.zeros(56)


def place(env, player=(0.0, 0.0, 0.0), ball=None, ball_vel=(0.0, 0.0, 0.0)) -> None:
    """Puts the player at (x, y, yaw) and the ball (resting height) at ``ball`` (x, y)."""
    s = env.scene
    s.place_walker(0, *player)
    if ball is not None:
        s.place_ball((ball[0], ball[1], 0.0), ball_vel)
    mujoco.mj_forward(s.model, s.data)


def throw_at_feet(env) -> None:
    """Player at the origin facing +x, ball rolled into its left foot: one contact step
    (the 4th step) with zero actions."""
    place(env, (0.0, 0.0, 0.0), ball=(0.5, 0.3), ball_vel=(-4.0, 0.0, 0.0))


def run(env, steps: int, action=ZERO):
    """Steps zero actions until ``steps`` are done or the episode ends; returns the last step."""
    out = None
    for _ in range(steps):
        out = env.step(action)
        if out[2] or out[3]:
            break
    return out
