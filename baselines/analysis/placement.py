"""Kick-offs with chosen ball and player positions, for counterfactual and probe analyses.

``reset_placed`` asks the env for the placement through ``reset(seed, options=...)``
(coordination contract 6: ``ball_pos``, ``player_pos``; the env validates them and keeps
the seed's headings) and checks the result in ``env.match_state()``. A ball *velocity*,
which the options do not carry, is set in the MuJoCo state afterwards; this adapter is the
only place that touches the simulation directly.
"""

from __future__ import annotations

from typing import Any

import numpy as np

#: Tolerance (m) of the placement check.
PLACEMENT_TOLERANCE = 1e-3


def _check(env: Any, ball_pos: np.ndarray | None, player_pos: np.ndarray | None) -> None:
    state = env.match_state()
    ok = True
    if ball_pos is not None:
        ok &= bool(np.allclose(state["ball_pos"][:2], ball_pos[:2], atol=PLACEMENT_TOLERANCE))
    if player_pos is not None:
        ok &= bool(np.allclose(state["player_pos"][:, :2], player_pos,
                               atol=PLACEMENT_TOLERANCE))
    if not ok:
        raise RuntimeError("the env ignored reset(options=...): placement needs a football env "
                           "with contract-6 placement (ball_pos, player_pos)")


def _set_ball_velocity(env: Any, velocity: np.ndarray) -> dict[str, Any]:
    import mujoco

    scene = env.game.scene
    vel = np.zeros(3)
    vel[: len(velocity)] = velocity
    scene.data.qvel[scene.ball_qvel:scene.ball_qvel + 3] = vel
    mujoco.mj_forward(scene.model, scene.data)
    return env._observations()


def reset_placed(env: Any, seed: int, ball_pos: Any = None, ball_vel: Any = None,
                 player_pos: Any = None) -> dict[str, Any]:
    """Resets a football parallel env with ``seed`` and places the given bodies.

    Args:
      ball_pos: (x, y) or (x, y, z) of the ball centre (as ``match_state()["ball_pos"]``).
      ball_vel: (vx, vy[, vz]) m/s given to the ball after placement.
      player_pos: (n, 2) root positions of all players (headings stay the seed's).
    Returns the observations of all agents at the placed kick-off.
    """
    bp = None if ball_pos is None else np.asarray(ball_pos, np.float64)
    pp = None if player_pos is None else np.asarray(player_pos, np.float64)
    options = {}
    if bp is not None:
        options["ball_pos"] = bp
    if pp is not None:
        options["player_pos"] = pp
    obs, _ = env.reset(seed=seed, options=options or None)
    _check(env, bp, pp)
    if ball_vel is not None:
        return _set_ball_velocity(env, np.asarray(ball_vel, np.float64))
    return obs


def pitch_half_extents(env: Any) -> tuple[float, float]:
    """Half length and half width (m) of the current field (inside the lines)."""
    p = env.pitch()
    return 0.5 * float(p["length"]), 0.5 * float(p["width"])
