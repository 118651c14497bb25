"""Batched training matches (one vector env, one actor call per agent and step) play and
record what one ``play_match`` per match does.

Batched and unbatched matrix products round differently in float32, and the physics
amplifies such differences over a match; so the test's agents act with a constant mean
(zero output weights, distinct biases): their actions, and so the matches, are then exact,
and the recorded observations show every row reaches the right player."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from gymnasium.vector import AutoresetMode

import football_env
from baselines.league.agent import AgentTeam
from baselines.league.batch import play_training_matches
from baselines.league.match import play_match
from football_env.vector import FootballSelfPlayVectorEnv
from tests.league.test_agent import _setup

KWARGS = {"team_size": 2, "walker": "boxhead", "time_limit": 0.6}


def _two_agents():
    env, a0 = _setup(seed=0)
    _, a1 = _setup(seed=1)
    for k, agent in enumerate((a0, a1)):
        weights = agent.learner.policy_state_dict()
        weights["mean.weight"] = torch.zeros_like(weights["mean.weight"])
        weights["mean.bias"] = torch.linspace(-0.5, 0.5, len(weights["mean.bias"])) * (k + 1)
        agent.actor.load_policy(weights)
    return env, [a0, a1]


def test_batched_matches_equal_one_play_match_each():
    kwargs = KWARGS
    env = football_env.parallel_env(**kwargs)
    _, agents = _two_agents()
    pairs, seeds = [(0, 1), (1, 1), (1, 0)], [5, 6, 7]
    envs = FootballSelfPlayVectorEnv(3, autoreset_mode=AutoresetMode.DISABLED, **kwargs)
    actors = [a.actor for a in agents]
    reports = play_training_matches(envs, actors, [a.config for a in agents], pairs, seeds,
                                    deterministic=True)
    envs.close()
    for (i, j), seed, report in zip(pairs, seeds, reports):
        sinks = ([], [])
        teams = [AgentTeam(agents[k].actor, agents[k].config, sinks[s].append,
                           deterministic=True) for s, k in enumerate((i, j))]
        out = play_match(env, teams[0], teams[1], seed=seed,
                         observers=[teams[0].observe, teams[1].observe])
        assert (report.result, report.score, report.steps) == (out.result, out.score,
                                                               out.steps)
        assert report.env_steps == (teams[0].steps, teams[1].steps)
        for side in (0, 1):
            np.testing.assert_allclose(report.channel_returns[side],
                                       teams[side].channel_returns.mean(0), rtol=1e-6)
            assert len(report.sequences[side]) == len(sinks[side]) > 0
            for ours, theirs in zip(report.sequences[side], sinks[side]):
                assert ours.keys() == theirs.keys()
                for key in ours:
                    if key.startswith("obs") or key in ("action", "reward"):
                        np.testing.assert_array_equal(ours[key], theirs[key], err_msg=key)
                    else:  # log-probabilities: batched float32 rounding
                        np.testing.assert_allclose(ours[key], theirs[key], rtol=1e-5,
                                                   err_msg=key)


def test_batched_matches_check_their_inputs():
    _, agents = _two_agents()
    envs = FootballSelfPlayVectorEnv(2, autoreset_mode=AutoresetMode.DISABLED, **KWARGS)
    with pytest.raises(ValueError, match="2 matches in the vector env, got 1 pairs"):
        play_training_matches(envs, [agents[0].actor], [agents[0].config], [(0, 0)], [1])
    envs.close()
    envs = FootballSelfPlayVectorEnv(1, **KWARGS)
    with pytest.raises(ValueError, match="autoreset disabled"):
        play_training_matches(envs, [agents[0].actor], [agents[0].config], [(0, 0)], [1])
    envs.close()
