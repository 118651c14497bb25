"""Kick-offs with chosen ball and player positions, for counterfactual and probe analyses.

``reset_placed`` asks the env for the placement through ``reset(seed, options=...)``
(coordination contract 6: ``ball_pos``, ``player_pos``) and checks the result in
``env.match_state()``. An env that ignores the options (older versions), and a ball
velocity (which the options do not carry), are handled by moving the bodies in the MuJoCo
state directly and re-observing; this adapter is the only place that does so.
"""

from __future__ import annotations

from typing import Any

import numpy as np

#: Tolerance (m) of the placement check.
PLACEMENT_TOLERANCE = 1e-3


def _matches(state: dict[str, Any], base: dict[str, Any] | None, ball_pos: np.ndarray | None,
             player_pos: np.ndarray | None) -> bool:
    ok = True
    if ball_pos is not None:
        ok &= bool(np.allclose(state["ball_pos"][:2], ball_pos[:2], atol=PLACEMENT_TOLERANCE))
    if player_pos is not None:
        ok &= bool(np.allclose(state["player_pos"][:, :2], player_pos[:, :2],
                               atol=PLACEMENT_TOLERANCE))
    if base is not None:  # everything not re-placed must be as in the base state
        ok &= bool(np.allclose(state["player_quat"], base["player_quat"], atol=1e-6))
    return ok


def _place_directly(env: Any, ball_pos: np.ndarray | None, ball_vel: np.ndarray | None,
                    player_pos: np.ndarray | None) -> dict[str, Any]:
    import mujoco

    scene = env.game.scene
    d = scene.data
    if ball_pos is not None or ball_vel is not None:
        pos = np.array(scene.ball_pos(), np.float64)
        if ball_pos is not None:
            pos[: len(ball_pos)] = ball_pos
        vel = np.zeros(3) if ball_vel is None else np.resize(np.asarray(ball_vel, float), 3)
        if ball_vel is not None and len(ball_vel) == 2:
            vel[2] = 0.0
        scene.place_ball(pos, vel)
    if player_pos is not None:
        for i, (x, y) in enumerate(np.asarray(player_pos)[:, :2]):
            adr = scene.root_qpos[i]
            d.qpos[adr:adr + 2] = (x, y)
    mujoco.mj_forward(scene.model, d)
    return env._observations()


def reset_placed(env: Any, seed: int, ball_pos: Any = None, ball_vel: Any = None,
                 player_pos: Any = None, base: dict[str, Any] | None = None) -> dict[str, Any]:
    """Resets a football parallel env with ``seed`` and places the given bodies.

    Args:
      ball_pos: (x, y) or (x, y, z) of the ball; ball_vel: (vx, vy[, vz]) m/s.
      player_pos: (n, 2) root positions of all players (headings stay the seed's).
      base: ``match_state()`` of the same seed without placement; when given, the result
        must keep its headings (checks that the env's options did not re-sample them).
    Returns the observations of all agents at the placed kick-off.
    """
    bp = None if ball_pos is None else np.asarray(ball_pos, np.float64)
    pp = None if player_pos is None else np.asarray(player_pos, np.float64)
    if pp is not None and pp.shape != (len(env.possible_agents), 2):
        raise ValueError(f"player_pos must be ({len(env.possible_agents)}, 2), got {pp.shape}")
    options = {}
    if bp is not None:
        options["ball_pos"] = tuple(float(v) for v in bp)
    if pp is not None:
        options["player_pos"] = pp
    obs, _ = env.reset(seed=seed, options=options or None)
    if ball_vel is None and _matches(env.match_state(), base, bp, pp):
        return obs
    if options:  # the env did not apply them: start from the seed's own kick-off
        env.reset(seed=seed)
    return _place_directly(env, bp, ball_vel, pp)


def pitch_half_extents(env: Any) -> tuple[float, float]:
    """Half length and half width (m) of the current field (inside the lines)."""
    p = env.pitch()
    return 0.5 * float(p["length"]), 0.5 * float(p["width"])
