"""What a transferable drill prior observes (Section 3.3 "Distilling Expert Drill Policies",
appendix "Drill Expert and Prior Policy Observation").

A prior sees the intersection of the drill's context with football's: proprioception,
plus the ball for dribble, shoot and kick-to-target; never a target, and never the goal
for shoot, "so that the prior learns a general kicking policy".
"""

from __future__ import annotations

import functools

import gymnasium as gym
from gymnasium import spaces


@functools.cache
def _default_keys(env_id: str) -> tuple[str, ...]:
    env = gym.make(env_id)
    try:
        return tuple(env.unwrapped.prior_observation_keys())
    finally:
        env.close()


def prior_observation_keys(env: str | gym.Env) -> tuple[str, ...]:
    """Observation keys a drill prior may see, for an env id (default configuration) or an env.

    For an id the environment is built once (about a second) and the answer cached.
    """
    if isinstance(env, str):
        return _default_keys(env)
    unwrapped = env.unwrapped
    if not hasattr(unwrapped, "prior_observation_keys"):
        raise TypeError(f"{type(unwrapped).__name__} is not a drill environment")
    return tuple(unwrapped.prior_observation_keys())


class PriorObservation(gym.ObservationWrapper):
    """Reduces a drill's ``Dict`` observation to ``prior_observation_keys``.

    The space (and each observation) is ordered as gymnasium's ``Dict`` orders keys
    (sorted), like the full drill and football spaces, so flattening agrees across them.
    """

    def __init__(self, env: gym.Env):
        super().__init__(env)
        self.keys = prior_observation_keys(env)
        self.observation_space = spaces.Dict(
            {k: env.observation_space[k] for k in self.keys})

    def observation(self, observation: dict) -> dict:
        return {k: observation[k] for k in self.observation_space.spaces}
