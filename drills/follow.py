"""``HumanoidFollow-v0``: follow a target moving at a fixed velocity (Table "Training drills").

Reward and fitness (appendix "Shaping Rewards", *Close to Target*):
``close_to_target = exp(-0.5 * ||x_player - x_target||)`` with horizontal positions
(player root, target on the ground). The ball is not used: it rests outside the
hoardings, out of reach and out of the observation.

Observation: proprioception (football's keys) plus

=============================== ======= ============ ====
key                             shape   frame        unit
=============================== ======= ============ ====
``target_ego_position``         (3,)    player root  m
``target_future_ego_positions`` (3K,)   player root  m
=============================== ======= ============ ====

with K = ``len(future_steps)`` (default 5: 0.3 to 1.5 s ahead). A prior sees
proprioception only. Configuration: ``drills.config.FollowConfig``.
"""

from __future__ import annotations

import numpy as np

from drills.config import FollowConfig
from drills.moving_target import MovingTargetDrill
from drills.rewards import closeness


class FollowEnv(MovingTargetDrill):
    """The follow drill; keywords are the fields of ``FollowConfig``."""

    config_class = FollowConfig
    channels = ("close_to_target",)
    reward_terms = ("close_to_target",)
    fitness_channel = "close_to_target"
    uses_ball = False

    def _place(self, rng: np.random.Generator) -> None:
        start = self._sample_target(rng)
        self.place_player_near(rng, start, self.config.start_distance)

    def _channels(self) -> dict[str, float]:
        return {"close_to_target": closeness(self.player_xy(), self.target_position(), 0.5)}
