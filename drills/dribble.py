"""``HumanoidDribble-v0``: keep the ball close to a moving target (Table "Training drills").

As follow, but the ball starts at rest on the target's start and the player near it.
Channels (appendix "Shaping Rewards", Dribble):

* ``ball_close_to_target``: ``exp(-0.5 * ||x_ball - x_target||)`` (horizontal); the
  environment reward and the fitness;
* ``velocity_player_to_ball``: football's channel (m/s);
* ``velocity_ball_to_target``: ball velocity towards the target (m/s).

Observation: proprioception, football's ball keys (``ball_ego_position``,
``ball_ego_linear_velocity``, ``ball_ego_angular_velocity``: (3,), player root frame,
m, m/s, rad/s), ``target_ego_position`` (3,) and ``target_future_ego_positions``
(3K,) (K points flattened; player root frame, m). A prior sees proprioception and the ball.
Configuration: ``drills.config.DribbleConfig``.
"""

from __future__ import annotations

import numpy as np

from drills.config import DribbleConfig
from drills.moving_target import MovingTargetDrill
from drills.rewards import closeness, velocity_ball_to_target, velocity_player_to_ball
from football_env.observations import BALL_KEYS


class DribbleEnv(MovingTargetDrill):
    """The dribble drill; keywords are the fields of ``DribbleConfig``."""

    config_class = DribbleConfig
    channels = ("ball_close_to_target", "velocity_player_to_ball", "velocity_ball_to_target")
    reward_terms = ("ball_close_to_target",)
    fitness_channel = "ball_close_to_target"
    football_keys = BALL_KEYS
    prior_context_keys = BALL_KEYS

    def _place(self, rng: np.random.Generator) -> None:
        start = self._sample_target(rng)
        self.place_ball_at_rest(start)
        self.place_player_near(rng, start, self.config.start_distance)

    def _channels(self) -> dict[str, float]:
        target = self.target_position()
        return {
            "ball_close_to_target": closeness(self.ball_xy(), target, 0.5),
            "velocity_player_to_ball": velocity_player_to_ball(self.scene),
            "velocity_ball_to_target": velocity_ball_to_target(self.scene, target),
        }
