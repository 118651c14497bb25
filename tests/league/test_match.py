"""Matches between teams, the single-agent view as a match runner, and matchmaking."""

from __future__ import annotations

import numpy as np
import pytest

import football_env
from baselines.league.evaluators import available_evaluators, evaluator_team
from baselines.league.match import (
    CallableTeam,
    match_result,
    play_match,
    sample_pair,
    team_players,
)

ENV_KW = dict(team_size=1, walker="boxhead", time_limit=0.6)


def test_play_match_between_evaluators_reports_a_consistent_outcome():
    env = football_env.parallel_env(**ENV_KW)
    out = play_match(env, evaluator_team("chaser", env), evaluator_team("random", env, seed=1),
                     seed=3)
    assert out.steps == 20
    assert out.result == int(np.sign(out.score[0] - out.score[1]))
    assert team_players(env, 0) == ["home_0"] and team_players(env, 1) == ["away_0"]
    assert set(available_evaluators("boxhead")) == {"random", "chaser", "chaser_shooter",
                                                    "defender", "league_boxhead"}
    assert available_evaluators("humanoid") == ["random"]
    with pytest.raises(ValueError, match="unknown policy"):
        evaluator_team("nobody", env)


def test_the_single_agent_view_with_other_policies_plays_the_same_match():
    """``FootballSingleAgentEnv(other_policies=...)`` is enough to run a match between two
    policies: deterministic chasers give the identical trajectory both ways."""
    env = football_env.parallel_env(team_size=2, walker="boxhead", time_limit=0.45)
    balls = []

    def record(observations, *args):
        balls.append(observations["home_0"]["ball_ego_position"].copy())

    play_match(env, evaluator_team("chaser", env), evaluator_team("chaser", env), seed=5,
               observers=[record])
    home_bot = evaluator_team("chaser", env)
    home_bot.reset(["home_0"])
    other = evaluator_team("chaser", env)
    other.reset(["home_1", "away_0", "away_1"])
    policies = {p: other._policies[p] for p in ("home_1", "away_0", "away_1")}
    single = football_env.FootballSingleAgentEnv(other_policies=policies, team_size=2,
                                                  walker="boxhead", time_limit=0.45)
    obs, _ = single.reset(seed=5)
    seen, done = [], False
    while not done:
        obs, _, term, trunc, info = single.step(home_bot({"home_0": obs})["home_0"])
        seen.append(obs["ball_ego_position"].copy())
        done = term or trunc
    np.testing.assert_allclose(np.array(seen), np.array(balls))


def test_match_result_reads_the_contract_key_or_the_score():
    assert match_result({"score": (2, 1)}, 0) == 1
    assert match_result({"score": (2, 1)}, 1) == -1
    assert match_result({"score": (0, 0)}, 0) == 0
    assert match_result({"score": np.array([0, 3]), "match_result": -1}, 0) == -1
    assert match_result({"score": np.array([0, 3]), "match_result": -1}, 1) == 1


def test_matchmaking_is_uniform_with_replacement():
    rng = np.random.default_rng(0)
    pairs = [sample_pair(3, rng) for _ in range(9000)]
    counts = np.zeros((3, 3))
    for i, j in pairs:
        counts[i, j] += 1
    np.testing.assert_allclose(counts / 9000, 1 / 9, atol=0.015)  # self-play included


def test_callable_team_clones_one_policy_per_player():
    made = []

    class Counter:
        def __init__(self):
            self.n = 0
            made.append(self)

        def __call__(self, observation):
            self.n += 1
            return np.zeros(3)

    team = CallableTeam(Counter)
    team.reset(["home_0", "home_1"])
    team({"home_0": None, "home_1": None})
    assert len(made) == 2 and all(m.n == 1 for m in made)
