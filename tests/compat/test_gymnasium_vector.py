"""Gymnasium's own vector envs over ``HumanoidFootball-v0`` (issue 10, item 1).

``SyncVectorEnv`` / ``AsyncVectorEnv`` batch each info key into one array typed after the
first sub-env that reports it (``VectorEnv._add_info``), so every info value must keep one
type and shape for the life of the env. A goal is forced in exactly one of two sub-envs
(``helpers.SCORING`` kick-off) and the batched infos must say which, with numeric arrays.
"""

from __future__ import annotations

import functools

import gymnasium as gym
import numpy as np
import pytest

import football_env  # noqa: F401 - registers HumanoidFootball-v0
from tests.compat.helpers import BOXHEAD_1V1, QUIET, SCORING, object_leaves

MAX_STEPS = 20  # the scripted goal comes on the 4th control step


def make(spawner) -> gym.Env:
    return gym.make("HumanoidFootball-v0", spawner=spawner, **BOXHEAD_1V1)


@pytest.mark.parametrize("vector", [gym.vector.SyncVectorEnv, gym.vector.AsyncVectorEnv],
                         ids=["sync", "async"])
@pytest.mark.parametrize("scoring_env", [0, 1])
def test_goal_in_one_sub_env_gives_numeric_info_arrays(vector, scoring_env):
    spawners = [QUIET, QUIET]
    spawners[scoring_env] = SCORING
    envs = vector([functools.partial(make, s) for s in spawners])
    try:
        _, reset_infos = envs.reset(seed=0)
        action = np.zeros(envs.action_space.shape, dtype=np.float32)
        for _ in range(MAX_STEPS):
            _, rewards, terminated, truncated, infos = envs.step(action)
            if rewards.any():  # the goal step
                break
        else:
            pytest.fail(f"no goal in {MAX_STEPS} steps of the scripted kick-off")
    finally:
        envs.close(timeout=10)  # a failed step leaves AsyncVectorEnv waiting: do not hang

    other = 1 - scoring_env
    assert not object_leaves(infos), object_leaves(infos)
    assert not object_leaves(reset_infos), object_leaves(reset_infos)
    assert set(reset_infos) == set(infos), "reset and step infos must have the same keys"
    assert all(infos[f"_{k}"].all() for k in infos if not k.startswith("_"))
    assert np.issubdtype(infos["goal_team"].dtype, np.integer)
    assert infos["goal_team"][scoring_env] == 0 and infos["goal_team"][other] == -1
    assert (infos["goal_scorer"] == -1).all()  # nobody touched the ball
    assert infos["score"].shape == (2, 2) and infos["score"].dtype == np.int64
    assert infos["score"][scoring_env].tolist() == [1, 0]
    assert infos["score"][other].tolist() == [0, 0]
    assert infos["touches"].shape == (2, 2) and infos["touches"].dtype == bool
    assert np.issubdtype(infos["possession"].dtype, np.integer)
    assert rewards[scoring_env] == 1.0 and rewards[other] == 0.0
    assert not terminated.any() and not truncated.any()
