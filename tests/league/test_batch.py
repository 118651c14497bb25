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
from baselines.league.agent import AgentTeam, LeagueAgent
from baselines.league.batch import play_training_matches
from baselines.league.evaluators import evaluator_team
from baselines.league.match import CallableTeam, play_match
from baselines.mpo.football import FOOTBALL_CHANNELS, football_observation_spec
from baselines.mpo.presets import smoke_config
from football_env.vector import FootballSelfPlayVectorEnv
from tests.league.test_agent import _setup
from wrappers import NPMPDecoder, NPMPLatentActionParallel
from wrappers.npmp import shipped_decoder_path

KWARGS = {"team_size": 2, "walker": "boxhead", "time_limit": 0.6}


def _constant_mean(agents):
    for k, agent in enumerate(agents):
        weights = agent.learner.policy_state_dict()
        weights["mean.weight"] = torch.zeros_like(weights["mean.weight"])
        weights["mean.bias"] = torch.linspace(-0.5, 0.5, len(weights["mean.bias"])) * (k + 1)
        agent.actor.load_policy(weights)
    return agents


def _two_agents():
    env, a0 = _setup(seed=0)
    _, a1 = _setup(seed=1)
    return env, _constant_mean([a0, a1])


def _compare_with_play_match(env, players, pairs, seeds, reports):
    """``players[k]``: a LeagueAgent (recorded) or a fixed CallableTeam (not recorded)."""
    for (i, j), seed, report in zip(pairs, seeds, reports):
        sinks = ([], [])
        teams = [players[k] if isinstance(players[k], CallableTeam) else
                 AgentTeam(players[k].actor, players[k].config, sinks[s].append,
                           deterministic=True) for s, k in enumerate((i, j))]
        learning = [s for s in (0, 1) if isinstance(teams[s], AgentTeam)]
        out = play_match(env, teams[0], teams[1], seed=seed,
                         observers=[teams[s].observe for s in learning])
        assert (report.result, report.score, report.steps) == (out.result, out.score,
                                                               out.steps)
        for side in (0, 1):
            if side not in learning:
                assert report.sequences[side] == [] and report.channel_returns[side] == []
                continue
            assert report.env_steps[side] == teams[side].steps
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


def test_batched_matches_equal_one_play_match_each():
    _, agents = _two_agents()
    env = football_env.parallel_env(**KWARGS)
    pairs, seeds = [(0, 1), (1, 1), (1, 0)], [5, 6, 7]
    envs = FootballSelfPlayVectorEnv(3, autoreset_mode=AutoresetMode.DISABLED, **KWARGS)
    reports = play_training_matches(envs, [a.actor for a in agents],
                                    [a.config for a in agents], pairs, seeds,
                                    deterministic=True)
    envs.close()
    _compare_with_play_match(env, agents, pairs, seeds, reports)


def test_fixed_opponents_play_their_rows_and_record_nothing():
    """A scripted bot as a training opponent (``Stage3Config.bot_opponents``): each of its
    (match, player) rows acts like the bot in ``play_match``, on that player's observation,
    and only the learning side is recorded."""
    _, agents = _two_agents()
    env = football_env.parallel_env(**KWARGS)
    chaser = evaluator_team("chaser", env)
    players = [*agents, chaser]
    pairs, seeds = [(0, 2), (1, 2), (1, 0)], [5, 6, 7]
    envs = FootballSelfPlayVectorEnv(3, autoreset_mode=AutoresetMode.DISABLED, **KWARGS)
    reports = play_training_matches(envs, [agents[0].actor, agents[1].actor, chaser],
                                    [agents[0].config, agents[1].config, None], pairs, seeds,
                                    deterministic=True)
    envs.close()
    _compare_with_play_match(env, players, pairs, seeds, reports)


def test_batched_latent_matches_decode_like_the_latent_wrapper():
    """Humanoids acting in the shipped decoder's latent space: one batched decode over every
    (match, player) row gives the matches that ``NPMPLatentActionParallel`` gives one by
    one (Stage 3's humanoid path)."""
    kwargs = {"team_size": 1, "time_limit": 0.3}
    decoder = NPMPDecoder.load(shipped_decoder_path("2019"))
    env = NPMPLatentActionParallel(football_env.parallel_env(**kwargs), decoder)
    space, action_space = env.observation_space("home_0"), env.action_space("home_0")
    assert action_space.shape == (60,)
    cfg = smoke_config(observation_spec=football_observation_spec(space),
                       channels=FOOTBALL_CHANNELS, use_lstm=False, batch_size=4,
                       encoder_sizes=(16,), policy_head_sizes=(16,), critic_head_sizes=(16,),
                       player_encoder_sizes=(8,), attention_heads=2, attention_dim=8,
                       replay_capacity=200)
    agents = _constant_mean([LeagueAgent(f"a{k}", space, action_space, cfg, {}, seed=k)
                             for k in range(2)])
    pairs, seeds = [(0, 1), (1, 0)], [3, 4]
    envs = FootballSelfPlayVectorEnv(2, autoreset_mode=AutoresetMode.DISABLED, **kwargs)
    reports = play_training_matches(envs, [a.actor for a in agents],
                                    [a.config for a in agents], pairs, seeds, decoder=decoder,
                                    deterministic=True)
    envs.close()
    _compare_with_play_match(env, agents, pairs, seeds, reports)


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
