"""The Stage 2 training drills (paper Section 3.3, Table "Training drills") as Gymnasium envs.

Importing the package registers ``HumanoidFollow-v0``, ``HumanoidDribble-v0``,
``HumanoidShoot-v0`` and ``HumanoidKickToTarget-v0`` (one humanoid, the football ball
and pitch). ``prior_observation_keys`` / ``PriorObservation`` give the reduced view a
transferable drill prior sees. See ``docs/drills.md``.
"""

from __future__ import annotations

import gymnasium as gym

import football_env  # noqa: F401 - headless rendering defaults, HumanoidFootball-v0
from drills.dribble import DribbleEnv
from drills.follow import FollowEnv
from drills.kick_to_target import KickToTargetEnv
from drills.prior import PriorObservation, prior_observation_keys
from drills.shoot import ShootEnv

#: Registered id -> entry point.
DRILLS = {
    "HumanoidFollow-v0": "drills.follow:FollowEnv",
    "HumanoidDribble-v0": "drills.dribble:DribbleEnv",
    "HumanoidShoot-v0": "drills.shoot:ShootEnv",
    "HumanoidKickToTarget-v0": "drills.kick_to_target:KickToTargetEnv",
}

__all__ = ["DRILLS", "DribbleEnv", "FollowEnv", "KickToTargetEnv", "PriorObservation",
           "ShootEnv", "prior_observation_keys"]

#: Registered id -> vector entry point (``drills.vector``).
VECTOR_ENTRY_POINTS = {
    "HumanoidFollow-v0": "drills.vector:follow",
    "HumanoidDribble-v0": "drills.vector:dribble",
    "HumanoidShoot-v0": "drills.vector:shoot",
    "HumanoidKickToTarget-v0": "drills.vector:kick_to_target",
}

for _id, _entry in DRILLS.items():
    if _id not in gym.registry:
        gym.register(id=_id, entry_point=_entry, vector_entry_point=VECTOR_ENTRY_POINTS[_id])
