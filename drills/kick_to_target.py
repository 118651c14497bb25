"""``HumanoidKickToTarget-v0``: kick the ball to a distant fixed target within a window.

Table "Training drills": "a small window of time (randomized between two and six
seconds) in which to manoeuvre the ball and kick it to a distant fixed target". The
window is drawn uniformly in ``window`` at reset; the ball may be touched during it.
After it closes the ball has ``settle_time`` seconds to travel, and a touch then ends
the episode (terminated). The ball starts at rest uniformly on the field, the player
near it, and the target at ``target_distance`` from the ball in a uniform direction,
inside the field (``field_margin``); it does not move during the episode.

Channels (appendix "Shaping Rewards", Kick-to-target):

* ``ball_close_to_target``: ``exp(-0.2 * ||x_ball - x_target||)`` (horizontal); the
  environment reward and the fitness, every step;
* ``velocity_player_to_ball``, ``velocity_ball_to_target``: shaping (m/s).

Observation: proprioception, football's ball keys, ``target_ego_position`` (3,) (player
root frame, m) and ``window_remaining`` (1,) (seconds left to touch the ball, 0 once
closed). A prior sees proprioception and the ball. Configuration:
``drills.config.KickToTargetConfig``.
"""

from __future__ import annotations

import numpy as np

from drills.base import DrillEnv
from drills.config import KickToTargetConfig
from drills.render import RED, Marker
from drills.rewards import closeness, velocity_ball_to_target, velocity_player_to_ball
from football_env import constants
from football_env.observations import BALL_KEYS


def sample_target(rng: np.random.Generator, ball: np.ndarray, distance: tuple[float, float],
                  room: np.ndarray) -> np.ndarray:
    """A point at ``distance`` from ``ball`` in a uniform direction inside ``[-room, room]``.

    Rejection-sampled; if no draw fits (a field too small for the distance), the last
    draw is clipped into the room.
    """
    for _ in range(constants.MAX_SPAWN_RETRIES):
        angle = rng.uniform(-np.pi, np.pi)
        target = ball + rng.uniform(*distance) * np.array([np.cos(angle), np.sin(angle)])
        if np.all(np.abs(target) <= room):
            return target
    return np.clip(target, -room, room)


class KickToTargetEnv(DrillEnv):
    """The kick-to-target drill; keywords are the fields of ``KickToTargetConfig``."""

    config_class = KickToTargetConfig
    channels = ("ball_close_to_target", "velocity_player_to_ball", "velocity_ball_to_target")
    reward_terms = ("ball_close_to_target",)
    fitness_channel = "ball_close_to_target"
    football_keys = BALL_KEYS
    prior_context_keys = BALL_KEYS
    task_state = ("target", "window_steps")

    def _setup(self) -> None:
        self.target = np.zeros(2)
        self.window_steps = 0
        self.settle_steps = int(round(self.config.settle_time / self.config.control_timestep))

    def _place(self, rng: np.random.Generator) -> None:
        room = self.field_room()
        ball = rng.uniform(-room, room)
        self.target = sample_target(rng, ball, self.config.target_distance, room)
        self.place_ball_at_rest(ball)
        self.place_player_near(rng, ball, self.config.start_distance)
        window = rng.uniform(*self.config.window)
        self.window_steps = int(round(window / self.config.control_timestep))

    @property
    def window_open(self) -> bool:
        """Whether the ball may still be touched in the step about to be taken."""
        return self.step_count < self.window_steps

    def _episode_steps(self) -> int:
        return min(self.max_steps, self.window_steps + self.settle_steps)

    def _terminated(self) -> bool:
        return bool(self.contacts.touch[0] and self.step_count > self.window_steps)

    def _channels(self) -> dict[str, float]:
        return {
            "ball_close_to_target": closeness(self.ball_xy(), self.target, 0.2),
            "velocity_player_to_ball": velocity_player_to_ball(self.scene),
            "velocity_ball_to_target": velocity_ball_to_target(self.scene, self.target),
        }

    def _context_bounds(self, key: str) -> tuple[float, float]:
        if key == "window_remaining":
            return 0.0, float(self.config.window[1] + self.config.control_timestep)
        return -np.inf, np.inf

    def _context(self) -> dict[str, np.ndarray]:
        left = max(0, self.window_steps - self.step_count) * self.config.control_timestep
        return {"target_ego_position": self.egocentric(self.target)[0],
                "window_remaining": np.array([left])}

    def _info(self) -> dict:
        return {"target_position": self.target.copy(),
                "window": self.window_steps * self.config.control_timestep,
                "window_open": self.window_open}

    def _markers(self) -> list[Marker]:
        return [Marker((float(self.target[0]), float(self.target[1]), 0.05), 0.5, RED)]
