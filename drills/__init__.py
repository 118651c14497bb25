"""The Stage 2 training drills (paper Section 3.3, Table "Training drills") as Gymnasium envs.

Importing this package or ``football_env`` registers ``HumanoidFollow-v0``, ``HumanoidDribble-v0``,
``HumanoidShoot-v0`` and ``HumanoidKickToTarget-v0`` (one humanoid, the football ball
and pitch). ``prior_observation_keys`` / ``PriorObservation`` give the reduced view a
transferable drill prior sees. See ``docs/drills.md``.
"""

from __future__ import annotations

import football_env  # noqa: F401 - chooses the GL backend before mujoco is imported
from drills.dribble import DribbleEnv
from drills.follow import FollowEnv
from drills.kick_to_target import KickToTargetEnv
from drills.prior import PriorObservation, prior_observation_keys
from drills.shoot import ShootEnv
from football_env import ENV_IDS

#: Registered drill id -> entry point (registered by ``import football_env``).
DRILLS = {k: v for k, v in ENV_IDS.items() if v.startswith("drills.")}

__all__ = ["DRILLS", "DribbleEnv", "FollowEnv", "KickToTargetEnv", "PriorObservation",
           "ShootEnv", "prior_observation_keys"]
