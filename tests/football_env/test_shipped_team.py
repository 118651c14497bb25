"""The trained BoxHead team shipped as package data (``league_boxhead``): found by name after
``pip install``, plays a match in NumPy, refuses envs it does not fit, joins the evaluator pool."""

import json

import numpy as np
import pytest

import football_env
from football_env.policies import (
    POLICIES,
    SHIPPED,
    resolve_policy,
    shipped_policy_fits,
    shipped_policy_path,
)


def test_the_shipped_team_is_package_data_with_its_provenance():
    assert "league_boxhead" in SHIPPED and "league_boxhead" in POLICIES
    path = shipped_policy_path("league_boxhead")
    assert path.exists() and path.with_suffix(".safetensors").exists()
    meta = json.loads(path.read_text())
    assert meta["walker"] == "boxhead" and meta["team_size"] == 1
    assert "baselines.stage3" in meta["provenance"]["command"]
    assert shipped_policy_fits("league_boxhead", "boxhead", 1)
    assert not shipped_policy_fits("league_boxhead", "boxhead", 2)
    assert not shipped_policy_fits("league_boxhead", "humanoid", 1)


def test_the_shipped_team_plays_a_match_by_name():
    env = football_env.parallel_env(walker="boxhead", team_size=1, time_limit=0.6)
    observations, _ = env.reset(seed=0)
    policies = {a: resolve_policy("league_boxhead", env, a, seed=i)
                for i, a in enumerate(env.possible_agents)}
    steps = 0
    while env.agents:
        actions = {a: policies[a](observations[a]) for a in env.agents}
        for a, action in actions.items():
            assert env.action_space(a).contains(action.astype(np.float32)), action
        observations, _, _, _, _ = env.step(actions)
        steps += 1
    assert steps == 20


def test_the_shipped_team_refuses_envs_it_was_not_trained_for():
    with pytest.raises(ValueError, match="teams of 1"):
        resolve_policy("league_boxhead", football_env.parallel_env(walker="boxhead"), "home_0")
    with pytest.raises(ValueError, match="boxhead"):
        resolve_policy("league_boxhead", football_env.parallel_env(team_size=1), "home_0")


def test_the_shipped_team_joins_the_boxhead_evaluator_pool():
    from baselines.league.evaluators import available_evaluators

    assert available_evaluators("boxhead") == ["random", "chaser", "chaser_shooter", "defender",
                                               "league_boxhead"]
    assert "league_boxhead" not in available_evaluators("boxhead", team_size=2)
    assert available_evaluators("humanoid") == ["random"]
