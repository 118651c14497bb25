"""Contact events of one control step: ball touches, falls, goals.

Touches follow dm_control's ``SoccerBall.after_substep`` (any ball contact
with a player's geom during any physics substep of the control step). A player
is *fallen* while a body part above the tibia touches the ground and upright
again after ``FALLEN_RECOVERY_STEPS`` consecutive control steps without such a
contact (appendix "Behavior Statistics", footnote on *Upright*).
"""

from __future__ import annotations

import numpy as np

from football_env import constants
from football_env.scene import Scene


class ContactTracker:
    """Accumulates touches and upper-body ground contacts over the substeps."""

    def __init__(self, scene: Scene):
        self.scene = scene
        n = scene.num_players
        self.touch = np.zeros(n, dtype=bool)
        self.ground = np.zeros(n, dtype=bool)
        self.fallen = np.zeros(n, dtype=bool)
        self._steps_clear = np.full(n, constants.FALLEN_RECOVERY_STEPS, dtype=np.int64)

    def reset(self) -> None:
        """Everyone upright at a kick-off (the touches of the current step are kept)."""
        self.ground[:] = False
        self.fallen[:] = False
        self._steps_clear[:] = constants.FALLEN_RECOVERY_STEPS

    def begin_step(self) -> None:
        self.touch[:] = False
        self.ground[:] = False

    def after_substep(self) -> None:
        """Reads the contacts of the substep just simulated."""
        s, d = self.scene, self.scene.data
        ncon = d.ncon
        if ncon == 0:
            return
        g = d.contact.geom[:ncon]
        g1, g2 = g[:, 0], g[:, 1]
        ball1, ball2 = g1 == s.ball_geom, g2 == s.ball_geom
        other = np.concatenate([g2[ball1], g1[ball2]])
        if other.size:
            owners = s.geom_player[other]
            self.touch[owners[owners >= 0]] = True
        ground1, ground2 = g1 == s.ground_geom, g2 == s.ground_geom
        body = np.concatenate([g2[ground1], g1[ground2]])
        if body.size:
            body = body[s.geom_upper_body[body]]
            self.ground[s.geom_player[body]] = True

    def end_step(self) -> None:
        """Updates the fallen flags with the paper's 10-step recovery rule."""
        self._steps_clear = np.where(self.ground, 0, self._steps_clear + 1)
        recovering = self._steps_clear < constants.FALLEN_RECOVERY_STEPS
        self.fallen = self.ground | (self.fallen & recovering)
