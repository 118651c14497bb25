"""Drill reward channels (appendix "Shaping Rewards", Table "Shaping rewards").

Velocities use football's definitions (``football_env.rewards``): a horizontal velocity
projected on the horizontal unit vector towards a target, in m/s; the player's velocity
is its root's linear ``cvel`` as in football's ``velocity_player_to_ball``. Distances
to a target on the ground are horizontal (the target has no height).
"""

from __future__ import annotations

import numpy as np

from football_env.rewards import velocity_to_target
from football_env.scene import Scene


def closeness(a_xy: np.ndarray, b_xy: np.ndarray, scale: float) -> float:
    """``exp(-scale * ||a - b||)`` of two horizontal positions (the paper's closeness terms)."""
    return float(np.exp(-scale * np.linalg.norm(np.asarray(a_xy) - np.asarray(b_xy))))


def velocity_player_to_ball(scene: Scene) -> float:
    """Player 0's horizontal velocity towards the ball (football's channel of that name)."""
    root = scene.root_body[0]
    return float(velocity_to_target(scene.data.xpos[root, :2], scene.data.cvel[root, 3:5],
                                    scene.ball_pos()[:2]))


def velocity_ball_to_target(scene: Scene, target_xy: np.ndarray) -> float:
    """The ball's horizontal velocity towards a point on the ground (m/s)."""
    return float(velocity_to_target(scene.ball_pos()[:2], scene.ball_vel()[:2],
                                    np.asarray(target_xy)))
