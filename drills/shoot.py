"""``HumanoidShoot-v0``: score with a budget of three ball contacts (Table "Training drills").

The ball starts at rest uniformly on the field (inside ``field_margin``), the player at
``start_distance`` from it with a random heading; the player attacks the +x (away) goal.
A *contact* is a control step in which the player touches the ball (the paper's
footnote: one kick is typically two or three such steps). The episode terminates
at a goal (either goal; an own goal scores 0), at a contact beyond ``touch_budget``, or
once the budget is spent and the ball is slower than ``settle_speed``.

Channels (appendix "Shaping Rewards", Shoot), football's own definitions
(``football_env.rewards.RewardChannels``):

* ``scoring``: 1 at the step the ball enters the away goal, else 0 (the fitness);
* ``velocity_ball_to_goal``: ball velocity towards the away goal's centre (m/s);
* ``velocity_player_to_ball``: (m/s), shaping.

Reward = ``scoring + velocity_ball_to_goal`` (both "included in the environment reward").

Observation: proprioception, football's ball keys and arena keys (goal posts, goal
centres and field corners, player root frame, m; see ``docs/observations.md``), and
``touches_left`` (1,) (contacts remaining). A prior sees proprioception and the ball,
never the goal (appendix "Drill Expert and Prior Policy Observation").
Configuration: ``drills.config.ShootConfig``.
"""

from __future__ import annotations

import numpy as np

from drills.base import DrillEnv
from drills.config import ShootConfig
from football_env.observations import ARENA_KEYS, BALL_KEYS
from football_env.rewards import RewardChannels


class ShootEnv(DrillEnv):
    """The shoot drill; keywords are the fields of ``ShootConfig``."""

    config_class = ShootConfig
    channels = ("scoring", "velocity_ball_to_goal", "velocity_player_to_ball")
    reward_terms = ("scoring", "velocity_ball_to_goal")
    fitness_channel = "scoring"
    football_keys = BALL_KEYS + ARENA_KEYS
    prior_context_keys = BALL_KEYS
    task_state = ("goal",)

    def _setup(self) -> None:
        self.rewards = RewardChannels(self.scene)
        self.goal = 0

    def _place(self, rng: np.random.Generator) -> None:
        room = self.field_room()
        ball = rng.uniform(-room, room)
        self.place_ball_at_rest(ball)
        self.place_player_near(rng, ball, self.config.start_distance)
        self.goal = 0

    def _on_substep(self) -> None:
        if self.goal == 0:
            self.goal = self.scene.goal_scored()

    @property
    def over_budget(self) -> bool:
        return self.touches > self.config.touch_budget

    def _channels(self) -> dict[str, float]:
        goal = 0 if self.over_budget else self.goal
        channels = self.rewards.compute(goal, 0 if self.touches else -1)
        return {k: float(channels[k][0]) for k in self.channels}

    def _terminated(self) -> bool:
        spent = self.touches >= self.config.touch_budget and not self.contacts.touch[0]
        settled = spent and np.linalg.norm(self.scene.ball_vel()) < self.config.settle_speed
        return bool(self.goal != 0 or self.over_budget or settled)

    def _context_bounds(self, key: str) -> tuple[float, float]:
        return 0.0, float(self.config.touch_budget)  # touches_left

    def _context(self) -> dict[str, np.ndarray]:
        return {"touches_left": np.array([max(0, self.config.touch_budget - self.touches)])}

    def _info(self) -> dict:
        return {"touches": self.touches, "goal": 0 if self.over_budget else self.goal}
