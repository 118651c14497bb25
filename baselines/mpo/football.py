"""MPO set up for the football env's observations and reward channels.

Paper, appendix "Agent Architecture": proprioception and the game context go
through their own encoders, teammates and opponents through the order-invariant
player attention. Section 3.4 / appendix "Shaping Rewards": football trains on
the scoring, conceding, closest-velocity-to-ball and velocity-ball-to-goal
channels, each with its own weight and discount (tuned by PBT in the paper; the
defaults here are starting points).
"""

from __future__ import annotations

import gymnasium as gym

from baselines.mpo.config import ObservationSpec, RewardChannel

#: Football's reward channels with starting weights (alpha) and discounts (gamma):
#: long-horizon sparse game rewards, short-horizon dense shaping.
FOOTBALL_CHANNELS = (
    RewardChannel("scoring", alpha=1.0, gamma=0.99),
    RewardChannel("conceding", alpha=1.0, gamma=0.99),
    RewardChannel("closest_velocity_to_ball", alpha=0.01, gamma=0.9),
    RewardChannel("velocity_ball_to_goal", alpha=0.01, gamma=0.9),
)

#: Context keys of the football observation (ball, goals, field corners).
_CONTEXT_PREFIXES = ("ball_", "team_goal_", "opponent_goal_", "field_")


def football_observation_spec(space: gym.spaces.Dict) -> ObservationSpec:
    """Roles of the football env's observation keys: proprio, context, teammates, opponents."""
    keys = tuple(space.spaces)
    # 1 v 1 spaces have no ``teammates`` key (no rows); the role stays named, so 1 v 1 and
    # larger teams build the same networks (``ObservationEncoder``: an absent key, no players)
    if "opponents" not in keys:
        raise KeyError(f"not a football observation space (keys {keys})")
    context = tuple(k for k in keys if k.startswith(_CONTEXT_PREFIXES))
    proprio = tuple(k for k in keys if k not in context and k not in ("teammates", "opponents"))
    return ObservationSpec(proprio=proprio, context=context, teammates="teammates",
                           opponents="opponents")
