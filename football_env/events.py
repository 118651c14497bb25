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

from collections.abc import Callable, Sequence

import numpy as np

from football_env import constants
from football_env.arrays import stack_rows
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
        self._ball_geom = scene.ball_geom
        self._geom_player = scene.geom_player.tolist()
        #: geom -> its player where it is an upper-body geom (falls), else -1
        self._upper_body_player = np.where(scene.geom_upper_body, scene.geom_player,
                                           -1).tolist()

    def reset(self) -> None:
        """Everyone upright at a kick-off (the touches of the current step are kept)."""
        self.fallen[:] = False
        self._steps_clear[:] = constants.FALLEN_RECOVERY_STEPS

    def begin_step(self, ball_near: bool | None = None) -> None:
        """Clears the touches; ``ball_near``: whether some player is within ``TOUCH_RANGE``
        of the ball now (None: read from the state; ``balls_within_reach``)."""
        s = self.scene
        self.touch[:] = False
        if ball_near is None:
            ball_near = balls_within_reach(s.data.xpos[s.root_body][None], s.ball_pos()[None])[0]
        self._ball_near = ball_near

    def after_substep(self) -> None:
        """Reads the ball contacts of the substep just simulated. Plain Python over the
        contact pairs: between physics substeps NumPy's per-call cost dominates (a
        handful of small array operations took 2.5x as long as this loop, interleaved
        with the physics)."""
        if not self._ball_near:
            return
        d = self.scene.data
        n = d.ncon
        if not n:
            return
        ball, owner = self._ball_geom, self._geom_player
        for a, b in d.contact.geom[:n].tolist():
            other = b if a == ball else a if b == ball else -1
            if other >= 0 and owner[other] >= 0:
                self.touch[owner[other]] = True

    def step_physics(self, on_substep: Callable[[], None] | None = None,
                     ball_near: bool | None = None, finish: bool = True) -> bool:
        """One control step of the scene's physics with its contacts tracked (and
        ``on_substep`` called after each substep); True if the physics blew up.
        ``ball_near`` as ``begin_step``; ``finish=False`` leaves ``end_step`` to the caller
        (``end_steps`` of several matches at once)."""
        self.begin_step(ball_near)
        if not self._ball_near:
            callback = on_substep
        elif on_substep is None:
            callback = self.after_substep
        else:
            def callback() -> None:
                self.after_substep()
                on_substep()

        unstable = self.scene.step_physics(callback)
        if finish:
            self.end_step()
        return unstable

    def end_step(self) -> None:
        """Reads upper-body ground contacts; updates the fallen flags (10-step rule)."""
        end_steps([self])


def balls_within_reach(root_xpos: np.ndarray, ball: np.ndarray) -> list[bool]:
    """(M,) whether some player's root (M, n, 3) is within ``TOUCH_RANGE`` of the ball (M, 3).

    Contact bookkeeping runs on every control step (and ``after_substep`` on every substep)
    over a few players and a few dozen contacts, sizes at which plain Python loops cost a
    fraction of the NumPy calls they replace (whose fixed cost dominates right after the
    physics, with cold caches)."""
    reach = TOUCH_RANGE ** 2
    near = []
    for roots, (bx, by, bz) in zip(root_xpos.tolist(), ball.tolist()):
        near.append(any((x - bx) * (x - bx) + (y - by) * (y - by) + (z - bz) * (z - bz) < reach
                        for x, y, z in roots))
    return near


def end_steps(trackers: Sequence[ContactTracker]) -> None:
    """``ContactTracker.end_step`` of M matches on replicas of one scene, in one pass:
    the upper-body ground contacts of each after its control step, then the fallen flags."""
    s = trackers[0].scene
    ground_geom, upper_owner = s.ground_geom, trackers[0]._upper_body_player
    ground = np.zeros((len(trackers), s.num_players), dtype=bool)
    for row, t in zip(ground, trackers):
        d = t.scene.data
        for a, b in d.contact.geom[: d.ncon].tolist():
            player = upper_owner[b] if a == ground_geom else (
                upper_owner[a] if b == ground_geom else -1)
            if player >= 0:
                row[player] = True
    steps = np.where(ground, 0, stack_rows([t._steps_clear for t in trackers]) + 1)
    fallen = ground | (stack_rows([t.fallen for t in trackers])
                       & (steps < constants.FALLEN_RECOVERY_STEPS))
    for t, steps_row, fallen_row in zip(trackers, steps, fallen):
        t._steps_clear, t.fallen = steps_row, fallen_row
