"""End to end: every knowledge analysis on a freshly initialised baselines.mpo LSTM agent
(BoxHead, short games), through the library and the command line."""

from __future__ import annotations

import json

import numpy as np
import pytest

torch = pytest.importorskip("torch")
pytest.importorskip("sklearn")

import football_env  # noqa: E402
from baselines.analysis import cli  # noqa: E402
from baselines.analysis.agent import MPOPolicy, initial_state, step, value_channels  # noqa: E402
from baselines.analysis.cpd import counterfactual_policy_divergence, write_cpd  # noqa: E402
from baselines.analysis.knowledge import analyse  # noqa: E402
from baselines.analysis.loading import load_agent  # noqa: E402
from baselines.analysis.pass_value import (  # noqa: E402
    pass_value_correlation,
    probe_scores,
    write_probe,
)
from baselines.analysis.prior_kl import write_prior_kl  # noqa: E402
from baselines.analysis.rollout import opponent_policies, play  # noqa: E402
from baselines.mpo.config import MPOConfig  # noqa: E402
from baselines.mpo.football import FOOTBALL_CHANNELS, football_observation_spec  # noqa: E402
from baselines.policy import Policy  # noqa: E402

TINY = dict(encoder_sizes=(16, 16), player_encoder_sizes=(8, 8), attention_heads=2,
            attention_dim=8, lstm_size=16, policy_head_sizes=(16,), critic_head_sizes=(16, 16))


def _config(space, seed=0):
    return MPOConfig(observation_spec=football_observation_spec(space),
                     channels=FOOTBALL_CHANNELS, use_lstm=True, seed=seed, **TINY)


def _agent(env, seed=0):
    torch.manual_seed(seed)
    space = env.observation_space("home_0")
    return MPOPolicy.from_config(space, env.action_space("home_0"), _config(space, seed),
                                 value_samples=2)


@pytest.fixture(scope="module", autouse=True)
def _one_thread():
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


def test_mpo_policy_steps_with_core_state_values_and_random_initial_states():
    env = football_env.parallel_env(walker="boxhead", time_limit=1.0)
    agent = _agent(env)
    obs, _ = env.reset(seed=0)
    batch = {k: np.stack([obs[a][k] for a in env.possible_agents]) for k in obs["home_0"]}
    out = step(agent, batch, initial_state(agent, 4))
    assert out.mean.shape == (4, 3) and np.all(out.std > 0)
    assert out.core.shape == (4, 32) and out.values.shape == (4, len(FOOTBALL_CHANNELS))
    assert agent.channels[0] == "scoring" and len(out.state) == 4  # policy and critic (h, c)
    again = step(agent, batch, initial_state(agent, 4))
    np.testing.assert_array_equal(again.values, out.values)  # seeded action samples
    a = initial_state(agent, 2, np.random.default_rng(0))
    b = initial_state(agent, 2, np.random.default_rng(1))
    assert not np.allclose(a[0], b[0]) and float(np.abs(a[0]).max()) <= 1.0


def test_every_analysis_writes_markdown_json_and_figures(tmp_path):
    env = football_env.parallel_env(walker="boxhead", time_limit=1.5)
    agent = _agent(env)
    cpd = counterfactual_policy_divergence(env, agent, states=2, replacements=1,
                                           show_progress=False)
    assert np.all(np.isfinite(cpd.kl)) and cpd.summary()["ball"]["mean"] >= 0
    write_cpd(cpd, tmp_path, {"agent": "fresh"})

    probe = football_env.parallel_env(scenario="probe", walker="boxhead", time_limit=0.3)
    pvc = pass_value_correlation(probe, agent, episodes=2, velocities=4, show_progress=False)
    outcomes = probe_scores(probe, agent, episodes=1, show_progress=False)
    write_probe(pvc, outcomes, tmp_path, None, {"opponent": "random"})

    priors = {"follow": _agent(env, 1), "shoot": _agent(env, 2)}
    games = play(env, agent, games=2, opponents=opponent_policies("random", env),
                 priors=priors, show_progress=False)
    assert games[0].core.shape == (games[0].recording.n_steps, 2, 32)
    assert set(games[0].priors) == {"follow", "shoot"}
    analyse(games, tmp_path, horizons=(5,), features=["agent_closest_to_ball",
                                                      "ball_in_home_half"],
            mlp=False, tsne_samples=60, min_positives=3, show_progress=False)
    write_prior_kl(games, tmp_path, window_s=0.3, weights=agent.channel_weights)

    for name in ("cpd", "probe", "knowledge", "prior_kl"):
        assert (tmp_path / f"{name}.md").read_text().startswith("# ")
        json.loads((tmp_path / f"{name}.json").read_text())
    for png in ("cpd", "knowledge_tsne", "prior_kl_events", "prior_kl_play"):
        assert (tmp_path / f"{png}.png").stat().st_size > 1000
    data = json.loads((tmp_path / "prior_kl.json").read_text())
    assert set(data["priors"]) == {"follow", "shoot"} and data["kicks"] >= 0


def test_trainer_checkpoints_load_with_weights_only(tmp_path):
    from baselines.mpo.learner import Learner

    env = football_env.parallel_env(walker="boxhead", time_limit=1.0)
    space, act = env.observation_space("home_0"), env.action_space("home_0")
    config = _config(space)
    learner = Learner(space, act, config)
    replay_like = {"obs": np.zeros((2, 3), np.float32)}  # Trainer checkpoints hold NumPy
    torch.save({"config": config.to_dict(), "learner": learner.state_dict(),
                "replay": replay_like}, tmp_path / "checkpoint.pt")
    agent = load_agent(str(tmp_path), space, act)
    obs, _ = env.reset(seed=0)
    batch = {k: v[None] for k, v in obs["home_0"].items()}
    expected = learner.policy(
        {k: torch.as_tensor(v[None], dtype=torch.float32) for k, v in batch.items()},
        learner.policy.initial_state(1))[0][0].detach().numpy()
    np.testing.assert_allclose(step(agent, batch, initial_state(agent, 1)).mean, expected,
                               rtol=1e-5, atol=1e-6)
    with pytest.raises(ValueError, match="expected"):
        load_agent("no/such/agent", space, act)


def test_cpd_command_on_a_fresh_agent(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("HUMANOID_FOOTBALL_PROGRESS", "0")
    cli.main(["cpd", "--agent", "init", "--walker", "boxhead", "--states", "1",
              "--replacements", "1", "--time-limit", "1", "--out", str(tmp_path)])
    assert capsys.readouterr().out.strip().endswith("cpd.md")
    data = json.loads((tmp_path / "cpd.json").read_text())
    assert data["agent"] == "init" and set(data["summary"]) >= {"ball", "home_1"}


def test_exported_policies_are_analysed_through_the_policy_protocol(tmp_path):
    pytest.importorskip("safetensors")
    from baselines.policy import export_policy

    env = football_env.parallel_env(walker="boxhead", time_limit=1.0)
    mpo = _agent(env)
    path = export_policy(tmp_path / "fresh", mpo.policy, env.action_space("home_0"),
                         walker="boxhead", walker_version=env.walker_version)
    agent = load_agent(str(path.with_suffix(".json")), env.observation_space("home_0"),
                       env.action_space("home_0"))
    assert isinstance(agent, Policy) and value_channels(agent) == ()  # no critic
    obs, _ = env.reset(seed=1)
    batch = {k: np.stack([obs[a][k] for a in env.possible_agents]) for k in obs["home_0"]}
    ours = step(agent, batch, initial_state(agent, 4))
    ref = step(mpo, batch, initial_state(mpo, 4))
    assert ours.values is None and ref.values is not None
    np.testing.assert_allclose(ours.mean, ref.mean, rtol=1e-4, atol=1e-5)
    np.testing.assert_allclose(ours.core, ref.core, rtol=1e-4, atol=1e-5)
    cpd = counterfactual_policy_divergence(env, agent, states=1, replacements=1,
                                           show_progress=False)
    assert np.all(np.isfinite(cpd.kl))
