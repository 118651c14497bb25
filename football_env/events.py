"""Contact events of one control step: ball touches, falls, goals.

Touches follow dm_control's ``SoccerBall.after_substep`` (any ball contact
with a player's geom during any physics substep of the control step); the
substeps are only searched when some player is within ``TOUCH_RANGE`` of the
ball at the start of the step, since no body part can reach it otherwise. A
player is *fallen* while a body part above the tibia touches the ground (read
at the end of each control step) and upright again after
``FALLEN_RECOVERY_STEPS`` consecutive control steps without such a contact
(appendix "Behavior Statistics", footnote on *Upright*).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from football_env import constants
from football_env.scene import Scene

#: Root-to-ball distance (m) beyond which no touch can happen within one 30 ms step:
#: the humanoid's reach from its pelvis (~1.1 m) + ball radius + 30 ms of a 30 m/s
#: ball (0.9 m) and of a 20 m/s kicking foot (0.6 m), rounded up with margin.
TOUCH_RANGE = 3.5


class ContactTracker:
    """Accumulates touches and upper-body ground contacts over the substeps."""

    def __init__(self, scene: Scene):
        self.scene = scene
        n = scene.num_players
        self.touch = np.zeros(n, dtype=bool)
        self.fallen = np.zeros(n, dtype=bool)
        self._steps_clear = np.full(n, constants.FALLEN_RECOVERY_STEPS, dtype=np.int64)
        self._ball_near = True

    def reset(self) -> None:
        """Everyone upright at a kick-off (the touches of the current step are kept)."""
        self.fallen[:] = False
        self._steps_clear[:] = constants.FALLEN_RECOVERY_STEPS

    def begin_step(self) -> None:
        s = self.scene
        self.touch[:] = False
        offsets = s.data.xpos[s.root_body] - s.ball_pos()
        self._ball_near = bool((np.einsum("nd,nd->n", offsets, offsets)
                                < TOUCH_RANGE ** 2).any())

    def _contacts(self) -> np.ndarray | None:
        d = self.scene.data
        return d.contact.geom[: d.ncon] if d.ncon else None

    def after_substep(self) -> None:
        """Reads the ball contacts of the substep just simulated."""
        if not self._ball_near:
            return
        g = self._contacts()
        if g is None:
            return
        s = self.scene
        other = g[:, ::-1][g == s.ball_geom]  # the geom in contact with the ball
        if other.size:
            owners = s.geom_player[other]
            self.touch[owners[owners >= 0]] = True

    def step_physics(self, on_substep: Callable[[], None] | None = None) -> bool:
        """One control step of the scene's physics with its contacts tracked (and
        ``on_substep`` called after each substep); True if the physics blew up."""
        self.begin_step()
        if not self._ball_near:
            callback = on_substep
        elif on_substep is None:
            callback = self.after_substep
        else:
            def callback() -> None:
                self.after_substep()
                on_substep()

        unstable = self.scene.step_physics(callback)
        self.end_step()
        return unstable

    def end_step(self) -> None:
        """Reads upper-body ground contacts; updates the fallen flags (10-step rule)."""
        s = self.scene
        ground = np.zeros(s.num_players, dtype=bool)
        g = self._contacts()
        if g is not None:
            body = g[:, ::-1][g == s.ground_geom]  # the geoms touching the ground
            ground[s.geom_player[body[s.geom_upper_body[body]]]] = True
        self._steps_clear = np.where(ground, 0, self._steps_clear + 1)
        recovering = self._steps_clear < constants.FALLEN_RECOVERY_STEPS
        self.fallen = ground | (self.fallen & recovering)
