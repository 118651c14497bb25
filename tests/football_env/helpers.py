"""Scripted kick-offs for rule tests."""

from __future__ import annotations

import numpy as np

import football_env

PITCH = (15.0, 11.0)  # arena half extents used by the rule tests


def placed_env(ball_pos, ball_vel=(0.0, 0.0, 0.0), players=None, **kwargs):
    """An env whose kick-offs put the ball and players exactly where asked.

    ``players``: (x, y, yaw) per player; default lines them up far from the ball.
    """
    def spawner(game, rng):
        scene = game.scene
        layout = players or [(-8.0 + 2.5 * i, -9.0, 0.0) for i in range(scene.num_players)]
        for i, (x, y, yaw) in enumerate(layout):
            scene.place_walker(i, x, y, yaw)
        scene.place_ball(ball_pos, ball_vel)

    kwargs.setdefault("pitch_half_size", PITCH)
    env = football_env.parallel_env(spawner=spawner, **kwargs)
    return env


def still(env):
    """Zero actions for every live agent."""
    return {a: np.zeros(env.action_space(a).shape) for a in env.agents}
