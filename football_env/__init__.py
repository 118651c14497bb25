"""humanoid-football: the 2v2 simulated humanoid football of Liu et al. (2021).

``football_env.parallel_env(**kwargs)`` gives the PettingZoo ``ParallelEnv``,
``football_env.env(**kwargs)`` its AEC form, and importing the package
registers every Gymnasium id of the suite (``ENV_IDS``): the single-agent view
``HumanoidFootball-v0`` and the four drills (their modules are imported only when
made). In a subprocess worker that has not imported the package, prefix the id with
the module: ``gym.make("football_env:HumanoidDribble-v0")``.
"""

from __future__ import annotations

from football_env.gl import choose_backend

choose_backend()  # before mujoco is first imported (football_env.gl)

import gymnasium as gym  # noqa: E402

from football_env.parallel_env import FootballParallelEnv  # noqa: E402
from football_env.scenarios import with_scenario  # noqa: E402
from football_env.single_agent import FootballSingleAgentEnv  # noqa: E402

__all__ = ["ENV_IDS", "FootballParallelEnv", "FootballSingleAgentEnv", "parallel_env", "env"]


def parallel_env(scenario: str = "football", **kwargs) -> FootballParallelEnv:
    """PettingZoo ParallelEnv; keywords as ``FootballParallelEnv``.

    ``scenario="probe"`` sets the probe task's defaults (``scenarios.probe_env_kwargs``);
    explicit keywords still win.
    """
    return FootballParallelEnv(**with_scenario(scenario, kwargs))


def env(scenario: str = "football", **kwargs):
    """PettingZoo AEC env (``parallel_to_aec`` of ``parallel_env``), with order enforcing
    and each action checked when it is given (``football_env.aec``)."""
    from pettingzoo.utils import wrappers
    from pettingzoo.utils.conversions import parallel_to_aec

    from football_env.aec import CheckedActions

    aec = parallel_to_aec(parallel_env(scenario, **kwargs))
    return wrappers.OrderEnforcingWrapper(CheckedActions(aec))


#: Every Gymnasium id of the suite -> entry point, registered on import.
ENV_IDS = {
    "HumanoidFootball-v0": "football_env.single_agent:FootballSingleAgentEnv",
    "HumanoidFollow-v0": "drills.follow:FollowEnv",
    "HumanoidDribble-v0": "drills.dribble:DribbleEnv",
    "HumanoidShoot-v0": "drills.shoot:ShootEnv",
    "HumanoidKickToTarget-v0": "drills.kick_to_target:KickToTargetEnv",
}

#: Every id -> its ``vector_entry_point`` (``gym.make_vec``): one process, matches or
#: drills stepped by native threads (``football_env.vector``, ``drills.vector``).
VECTOR_ENTRY_POINTS = {
    "HumanoidFootball-v0": "football_env.vector:FootballVectorEnv",
    "HumanoidFollow-v0": "drills.vector:follow",
    "HumanoidDribble-v0": "drills.vector:dribble",
    "HumanoidShoot-v0": "drills.vector:shoot",
    "HumanoidKickToTarget-v0": "drills.vector:kick_to_target",
}

for _id, _entry in ENV_IDS.items():
    if _id not in gym.registry:
        gym.register(id=_id, entry_point=_entry, vector_entry_point=VECTOR_ENTRY_POINTS[_id])
