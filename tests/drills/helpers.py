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
    s.data.qacc_warmstart[:] = 0.0  # as after a reset, so a placed state always evolves alike
    mujoco.mj_forward(s.model, s.data)


#: Control steps ``throw_at_feet`` takes to reach the foot (the contact step is this one).
THROW_STEPS = 5


def throw_at_feet(env) -> None:
    """Player at the origin facing +x, ball rolled sideways into its left foot: one
    contact step (step ``THROW_STEPS``) with zero actions (the default 2019 body)."""
    place(env, (0.0, 0.0, 0.0), ball=(0.0, 0.9), ball_vel=(0.0, -4.0, 0.0))


def run(env, steps: int, action=ZERO):
    """Steps zero actions until ``steps`` are done or the episode ends; returns the last step."""
    out = None
    for _ in range(steps):
        out = env.step(action)
        if out[2] or out[3]:
            break
    return out
