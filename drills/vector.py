"""Vectorised drills: N drills of one kind in one process, stepped by native threads.

The drill counterpart of ``football_env.vector``: the drill's scene is compiled once,
the other N - 1 drills run on replicas of it (``DrillEnv.replica``), and a step runs
each worker thread over its chunk of drills (whole ``DrillEnv.step`` calls, so every
drill follows exactly the trajectory of a single env with the same seed). Results,
infos and autoreset are those of Gymnasium's ``SyncVectorEnv``
(``football_env.vector.ThreadedSyncVectorEnv``). Registered as the drills'
``vector_entry_point``::

    envs = gym.make_vec("HumanoidDribble-v0", num_envs=8, vectorization_mode="vector_entry_point")
"""

from __future__ import annotations

from typing import Any

from gymnasium.vector import AutoresetMode

from drills.base import DrillEnv
from drills.dribble import DribbleEnv
from drills.follow import FollowEnv
from drills.kick_to_target import KickToTargetEnv
from drills.prior import PriorObservation
from drills.shoot import ShootEnv
from football_env.vector import ChunkRunner, ThreadedSyncVectorEnv, replicate


class DrillVectorEnv(ThreadedSyncVectorEnv):
    """``num_envs`` drills of class ``drill``; keywords are the drill's config fields.

    Args:
      drill: a ``DrillEnv`` subclass.
      num_envs: drills.
      num_threads: worker threads (default: ``football_env.vector.default_num_threads``).
      autoreset_mode: Gymnasium ``AutoresetMode`` (default ``NEXT_STEP``).
      max_episode_steps: not supported (``gym.make_vec`` passes None); use ``time_limit``.
    """

    def __init__(self, drill: type[DrillEnv], num_envs: int, num_threads: int | None = None,
                 autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
                 max_episode_steps: int | None = None, prior_view: bool = False,
                 **overrides: Any):
        if max_episode_steps is not None:
            raise ValueError("max_episode_steps is not supported; use time_limit (seconds)")
        if overrides.get("render_mode") is not None:
            raise ValueError("the vector envs do not render; render a single env instead")
        overrides.pop("render_mode", None)
        if not isinstance(num_envs, int) or num_envs < 1:
            raise ValueError(f"num_envs must be a positive integer, got {num_envs!r}")
        runner = ChunkRunner(num_envs, num_threads, overrides.get("walker"))
        envs = replicate(drill(**overrides), num_envs, runner.chunks,
                         lambda env, share: env.replica(share))
        if prior_view:
            envs = [PriorObservation(env) for env in envs]
        super().__init__(envs, runner, autoreset_mode)


def follow(num_envs: int, **kwargs: Any) -> DrillVectorEnv:
    return DrillVectorEnv(FollowEnv, num_envs, **kwargs)


def dribble(num_envs: int, **kwargs: Any) -> DrillVectorEnv:
    return DrillVectorEnv(DribbleEnv, num_envs, **kwargs)


def shoot(num_envs: int, **kwargs: Any) -> DrillVectorEnv:
    return DrillVectorEnv(ShootEnv, num_envs, **kwargs)


def kick_to_target(num_envs: int, **kwargs: Any) -> DrillVectorEnv:
    return DrillVectorEnv(KickToTargetEnv, num_envs, **kwargs)
