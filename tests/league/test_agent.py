"""A population member: acting for its team, replay, learning, theta^h, inheritance, files."""

from __future__ import annotations

import numpy as np
import torch

import football_env
from baselines.league.agent import LeagueAgent, PolicyPrior, load_policy_snapshot
from baselines.league.evaluators import evaluator_team
from baselines.league.match import play_match
from baselines.mpo.football import FOOTBALL_CHANNELS, football_observation_spec
from baselines.mpo.presets import smoke_config


def _setup(seed: int = 0):
    torch.set_num_threads(1)
    env = football_env.parallel_env(team_size=1, walker="boxhead", time_limit=0.9)
    space = env.observation_space("home_0")
    cfg = smoke_config(observation_spec=football_observation_spec(space),
                       channels=FOOTBALL_CHANNELS, use_lstm=False, min_replay_size=20,
                       replay_ratio=8.0, batch_size=4, encoder_sizes=(16, 16),
                       policy_head_sizes=(16,), critic_head_sizes=(16, 16),
                       player_encoder_sizes=(8,), attention_heads=2, attention_dim=8,
                       replay_capacity=500)
    theta = {"alpha/scoring": 2.0, "gamma/scoring": 0.95, "policy_lr": 1e-3, "critic_lr": 2e-3}
    agent = LeagueAgent("a0", space, env.action_space("home_0"), cfg, theta, seed=seed)
    return env, agent


def _play(env, agent, other):
    home, away = agent.team(), other.team()
    out = play_match(env, home, away, seed=1, observers=[home.observe, away.observe])
    agent.add_experience([], home.steps)
    other.add_experience([], away.steps)
    return out


def test_agent_plays_records_learns_and_applies_its_hyperparameters():
    env, agent = _setup()
    assert agent.learner.alphas[0].item() == 2.0
    assert np.isclose(agent.learner.gammas[0].item(), 0.95)
    assert agent.learner.critic_opt.param_groups[0]["lr"] == 2e-3
    out = _play(env, agent, agent)  # self-play: both sides feed the same replay
    assert agent.env_steps == 2 * out.steps and len(agent.replay) > 0
    stats = agent.learn()
    assert stats["updates"] > 0 and "critic_loss" in stats
    agent.set_hyperparameters({**agent.theta, "alpha/scoring": 0.5, "policy_lr": 5e-4})
    assert agent.learner.alphas[0].item() == 0.5
    assert agent.learner.policy_opt.param_groups[0]["lr"] == 5e-4
    assert agent.config.channels[0].alpha == 0.5


def test_inherit_copies_networks_but_keeps_the_childs_replay():
    env, parent = _setup(0)
    _, child = _setup(1)
    _play(env, child, child)
    size = len(child.replay)
    child.inherit(parent)
    for k, v in parent.learner.policy.state_dict().items():
        torch.testing.assert_close(child.learner.policy.state_dict()[k], v)
    for k, v in parent.learner.critic.state_dict().items():
        torch.testing.assert_close(child.learner.critic.state_dict()[k], v)
    assert len(child.replay) == size


def test_checkpoint_round_trip_with_weights_only_load(tmp_path):
    env, agent = _setup()
    _play(env, agent, agent)
    agent.learn()
    agent.save(tmp_path / "a0.pt")
    _, restored = _setup(7)
    restored.load(tmp_path / "a0.pt")
    assert restored.env_steps == agent.env_steps and len(restored.replay) == len(agent.replay)
    assert restored.theta == agent.theta
    batch_a = agent.replay.sample(4, np.random.default_rng(0))
    batch_b = restored.replay.sample(4, np.random.default_rng(0))
    for k in batch_a:
        np.testing.assert_array_equal(batch_a[k], batch_b[k])
    # Identical learner state: the next update (same global torch seed) is identical.
    torch.manual_seed(0)
    loss_a = agent.learner.step(batch_a)["critic_loss"]
    torch.manual_seed(0)
    assert restored.learner.step(batch_b)["critic_loss"] == loss_a
    assert not list(tmp_path.glob(".*partial*"))


def test_snapshot_is_an_exported_policy_that_acts_like_the_agent_and_serves_as_prior(tmp_path):
    from baselines.policy import load_policy

    env, agent = _setup()
    agent.save_snapshot(tmp_path / "snap.safetensors", "boxhead", env.walker_version,
                        {"agent": "a0"})
    numpy_policy = load_policy(tmp_path / "snap.json")  # contract 4, NumPy only
    assert numpy_policy.metadata["agent"] == "a0"
    obs, _ = env.reset(seed=0)
    team = agent.team(record=False, deterministic=True)
    team.reset(["home_0"])
    np.testing.assert_allclose(numpy_policy(obs["home_0"]),
                               team({"home_0": obs["home_0"]})["home_0"], atol=1e-5)
    out = play_match(env, evaluator_team(str(tmp_path / "snap.safetensors"), env),
                     evaluator_team("random", env), seed=0)
    assert out.steps > 0
    policy, meta = load_policy_snapshot(tmp_path / "snap.json", env.observation_space("home_0"),
                                        env.action_space("home_0"))
    prior = PolicyPrior(policy)
    seq = {k: torch.as_tensor(v, dtype=torch.float32)[None, None] for k, v in
           obs["home_0"].items()}
    mean, std = prior(seq)
    assert mean.shape == (1, 1, 3) and torch.all(std > 0)
