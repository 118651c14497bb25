"""The knowledge analyses on a Stage 3 BoxHead run (1v1, feed-forward agents), loaded from its
workdir: the top agent's file with its critic, or a snapshot file (no critic) without values."""

from __future__ import annotations

import json

import numpy as np
import pytest

torch = pytest.importorskip("torch")
pytest.importorskip("sklearn")

import football_env  # noqa: E402
from baselines.analysis import cli  # noqa: E402
from baselines.analysis.agent import (  # noqa: E402
    MPOPolicy,
    initial_state,
    stack_observations,
    step,
    value_channels,
)
from baselines.analysis.loading import agent_info, load_agent  # noqa: E402
from baselines.mpo.football import FOOTBALL_CHANNELS  # noqa: E402
from baselines.stage3.config import tiny  # noqa: E402
from baselines.stage3.train import Stage3Run  # noqa: E402
from benchmarks.knowledge_boxhead import headline  # noqa: E402


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    """A finished tiny BoxHead 1v1 run: population 2, a few 0.45 s matches, no PBT event."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    workdir = tmp_path_factory.mktemp("stage3")
    config = tiny(population=2, train_time_limit=0.45, eval_time_limit=0.3, eval_matches=2,
                  max_env_steps=60, minutes=30.0, eval_every_steps=1000, eligible_steps=1000,
                  snapshot_every_evals=1)
    run = Stage3Run(config, workdir, show_progress=False)
    run.run()
    run.close()
    yield workdir
    torch.set_num_threads(threads)


@pytest.fixture(autouse=True)
def _quiet(monkeypatch):
    monkeypatch.setenv("HUMANOID_FOOTBALL_PROGRESS", "0")


def _spaces(env):
    return env.observation_space("home_0"), env.action_space("home_0")


def test_a_run_dir_loads_its_top_agent_with_the_critic(run_dir):
    league = json.loads((run_dir / "league.json").read_text())
    ratings = league["elo"]["ratings"]
    names = [f.split(".")[0] for f in league["agent_files"]]
    info = agent_info(str(run_dir))
    assert info.kind == "policy_file" and info.walker == "boxhead" and info.team_size == 1
    assert info.path.parent == run_dir / "policies"  # the agent file, not the resume state
    top = info.path.name.split(".")[0]
    assert ratings[top] == max(ratings[n] for n in names)

    env = football_env.parallel_env(walker="boxhead", team_size=1, time_limit=1.0)
    agent = load_agent(str(run_dir), *_spaces(env))
    assert isinstance(agent, MPOPolicy) and agent.initial_state(2) == ()  # feed-forward
    assert value_channels(agent) == tuple(c.name for c in FOOTBALL_CHANNELS)
    theta = league["thetas"][names.index(top)]
    assert agent.channel_weights[0] == pytest.approx(theta["alpha/scoring"])
    obs, _ = env.reset(seed=0)
    batch = stack_observations([obs["home_0"], obs["away_0"]])
    out = step(agent, batch, initial_state(agent, 2))
    assert out.values.shape == (2, 4) and np.all(np.isfinite(out.values))
    assert out.core.shape == (2, agent.policy.torso.out_dim)  # the torso output

    # A snapshot of the same run (a file without a critic): same kind of policy and torso, no
    # values; both accept the 2v2 probe's observations (player attention of any size).
    snapshot = run_dir / "evaluators" / "snapshot_0.json"
    exported = load_agent(str(snapshot), *_spaces(env))
    assert value_channels(exported) == ()
    same = load_agent(str(run_dir / "policies" / f"{exported.metadata['agent']}.json"),
                      *_spaces(env))
    probe = football_env.parallel_env(scenario="probe", walker="boxhead")
    pobs, _ = probe.reset(seed=0)
    pbatch = stack_observations([pobs["home_0"], pobs["home_1"]])
    ours, theirs = step(same, pbatch, ()), step(exported, pbatch, ())
    assert theirs.values is None and ours.values.shape == (2, 4)
    assert theirs.mean.shape == ours.mean.shape and theirs.core.shape == ours.core.shape
    # The torch agent built from the file acts as the file's NumPy policy does.
    from baselines.policy import load_policy

    numpy_twin = step(load_policy(info.path), pbatch, ())
    np.testing.assert_allclose(numpy_twin.mean, step(agent, pbatch, ()).mean, rtol=1e-4,
                               atol=1e-5)

    # The resume checkpoints are private to the run: the analyses point to the agent files.
    with pytest.raises(ValueError, match="resume checkpoint.*policies/agent_"):
        load_agent(str(run_dir / "agents" / league["agent_files"][0]), *_spaces(env))


def test_every_analysis_runs_on_the_run_dir(run_dir, tmp_path, capsys):
    agent = ["--agent", str(run_dir), "--out", str(tmp_path)]
    cli.main(["cpd", *agent, "--states", "2", "--replacements", "1"])
    cli.main(["probe", *agent, "--episodes", "1", "--kickoffs", "2", "--velocities", "4",
              "--grid", "3"])
    cli.main(["knowledge", *agent, "--games", "2", "--time-limit", "3", "--horizons", "5",
              "--no-mlp", "--tsne-samples", "60", "--features", "ball_in_away_half",
              "agent_closest_to_ball", "agent_close_to_ball", "agent_in_away_half"])
    cli.main(["prior-kl", *agent, "--games", "1", "--time-limit", "2"])
    printed = capsys.readouterr()
    assert printed.out.split() == [str(tmp_path / f"{n}.md")
                                   for n in ("cpd", "probe", "knowledge", "prior_kl")]
    assert "no priors given" in printed.err

    data = {n: json.loads((tmp_path / f"{n}.json").read_text())
            for n in ("cpd", "probe", "knowledge", "prior_kl")}
    for png in ("cpd", "probe_value_maps", "knowledge_tsne", "prior_kl_play"):
        assert (tmp_path / f"{png}.png").stat().st_size > 1000
    cpd = data["cpd"]["summary"]
    assert set(cpd) == {"ball", "away_0", "all_opponents"}  # 1v1: ball and the opponent
    assert all(np.isfinite(v["mean"]) and v["mean"] >= 0 for v in cpd.values())
    assert data["cpd"]["trained_team_size"] == 1

    probe = data["probe"]
    assert probe["probe_score"]["episodes"] == 1
    assert set(probe["pass_value_correlation"]) == {"passer", "receiver"}
    assert "trained 1v1" in (tmp_path / "probe.md").read_text()

    knowledge = data["knowledge"]
    assert knowledge["internal_state"] == "torso output"
    probed = [r for r in knowledge["probes"].values() if "lr_core" in r]
    assert probed and all(0.0 <= r["lr_core"]["mean"] <= 1.0 for r in probed)

    prior = data["prior_kl"]
    assert prior["priors"] == {} and "No priors were given" in (tmp_path / "prior_kl.md"
                                                                ).read_text()
    assert set(prior["value_means"]) == set(value_channels(load_agent(
        str(run_dir), *_spaces(football_env.parallel_env(walker="boxhead", team_size=1)))))
    timeline = prior["value_timeline"]["values"]["scoring"]
    assert len(timeline) > 10 and np.all(np.isfinite(timeline))

    summary = {n: headline(c, data[n]) for n, c in (("cpd", "cpd"), ("probe", "probe"),
                                                    ("knowledge", "knowledge"),
                                                    ("prior_kl", "prior-kl"))}
    assert np.isfinite(summary["cpd"]["ball/all_opponents"])
    assert summary["knowledge"]["features_probed"] == len(probed)
    assert summary["prior_kl"]["priors"] == "none given"


def test_an_exported_policy_is_analysed_without_values(run_dir, tmp_path):
    agent = ["--agent", str(run_dir / "evaluators" / "snapshot_0.json"), "--out", str(tmp_path)]
    cli.main(["probe", *agent, "--episodes", "1", "--kickoffs", "1", "--grid", "3"])
    cli.main(["prior-kl", *agent, "--games", "1", "--time-limit", "1"])
    probe = json.loads((tmp_path / "probe.json").read_text())
    assert "pass_value_correlation" not in probe and not (tmp_path / "probe_value_maps.png"
                                                          ).exists()
    assert any("no per-channel values" in n for n in probe["notes"])
    prior = json.loads((tmp_path / "prior_kl.json").read_text())
    assert prior["value_means"] == {}
    assert "no per-channel values" in (tmp_path / "prior_kl.md").read_text()
