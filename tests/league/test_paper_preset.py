"""``--preset paper --tiny``: the paper's setup at CI scale, and one agent file for every consumer.

One module-scoped run (a tiny Stage 2 follow prior through the shipped decoder, then
``python -m baselines.stage3 --preset paper --tiny`` regularised to it) feeds every test:
the run acts in the NPMP latent space with the prior-KL on, its agents are self-describing
files, and the main command, ``resolve_policy``, the evaluators and the analyses (CPD, pass
value, knowledge probes, prior-KL) all load them through ``baselines.policy.load_policy``.
"""

from __future__ import annotations

import csv
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

torch = pytest.importorskip("torch")
pytest.importorskip("sklearn")

import football_env  # noqa: E402
from baselines.common.files import file_sha256  # noqa: E402
from baselines.stage3 import cli as stage3_cli  # noqa: E402
from baselines.stage3.config import tiny  # noqa: E402
from wrappers.npmp import shipped_decoder_path  # noqa: E402

REPO = Path(__file__).resolve().parents[2]
SIZE = ["--population", "2", "--max-env-steps", "400", "--eval-every", "400"]


@pytest.fixture(scope="module")
def paper_run(tmp_path_factory):
    """(stage 2 workdir, stage 3 workdir) of a tiny paper-preset run with one drill prior."""
    from baselines.stage2.cli import main as stage2

    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    os.environ["HUMANOID_FOOTBALL_PROGRESS"] = "0"
    root = tmp_path_factory.mktemp("paper")
    stage2(["--tiny", "--preset", "paper", "--drills", "follow", "--workdir", str(root / "s2"),
            "--no-progress"])
    prior = root / "s2" / "priors" / "follow.safetensors"
    stage3_cli.main(["--preset", "paper", "--tiny", *SIZE, "--priors", str(prior),
                     "--workdir", str(root / "s3"), "--no-progress"])
    yield root / "s2", root / "s3"
    torch.set_num_threads(threads)


def test_tiny_shrinks_the_chosen_preset_and_keeps_the_paper_setup():
    cfg = tiny("paper")
    assert (cfg.walker, cfg.team_size, cfg.decoder) == ("humanoid", 2, "npmp_decoder_2019")
    assert cfg.mpo["use_lstm"] and cfg.eval_time_limit == 1.0 and cfg.population == 3
    assert cfg.decoder_file() == str(shipped_decoder_path("2019"))
    assert cfg.snapshot_every_evals == 0  # the held-out pool, not rolling snapshots
    box = stage3_cli.config_from_args(stage3_cli.build_parser().parse_args(
        ["--workdir", "x", "--tiny"]))
    assert (box.walker, box.decoder, box.preset) == ("boxhead", None, "boxhead+tiny")


def test_the_paper_preset_says_in_one_line_when_no_priors_are_available(tmp_path):
    with pytest.raises(SystemExit) as exit_:
        stage3_cli.main(["--preset", "paper", "--tiny", "--workdir", str(tmp_path)])
    message = str(exit_.value)
    assert "\n" not in message and "no humanoid drill priors ship" in message
    assert "--priors" in message and "--ablation no_priors" in message
    assert not (tmp_path / "league.json").exists()
    from baselines.stage3.train import Stage3Run

    with pytest.raises(ValueError, match="no humanoid drill priors ship"):  # the API says so too
        Stage3Run(tiny("paper"), tmp_path / "api", show_progress=False)


def test_the_run_acts_in_the_latent_space_with_the_prior_kl(paper_run):
    s2, s3 = paper_run
    config = json.loads((s3 / "config.json").read_text())
    assert config["preset"] == "paper+tiny" and config["walker"] == "humanoid"
    assert config["decoder"] == "npmp_decoder_2019" and config["mpo"]["use_lstm"]
    assert config["priors"] == [str(s2 / "priors" / "follow.safetensors")]
    with open(s3 / "metrics.csv") as f:
        kls = [float(r["prior_kl"]) for r in csv.DictReader(f) if r.get("prior_kl")]
    assert kls and all(np.isfinite(kls)) and max(kls) > 0  # the KL to the prior is optimised
    league = json.loads((s3 / "league.json").read_text())
    assert list(league["pool"]) == ["random"]  # the humanoid pool: no rolling snapshots
    assert {"lambda", "beta/0"} <= set(league["thetas"][0])


def test_every_agent_is_one_self_describing_file(paper_run):
    from baselines.policy import load_policy

    _, s3 = paper_run
    for k in range(2):
        policy = load_policy(s3 / "policies" / f"agent_{k}.json")
        meta = policy.metadata
        assert meta["action_space"] == "npmp_latent" and meta["action_size"] == 60
        assert meta["decoder"]["name"] == "npmp_decoder_2019"
        assert meta["decoder"]["sha256"] == file_sha256(shipped_decoder_path("2019"))
        assert meta["recurrent_state"] == [[16], [16]] and meta["team_size"] == 2
        assert meta["provenance"]["preset"] == "paper+tiny" and meta["provenance"]["stage"] == 3
        assert policy.has_critic and meta["critic"]["channels"][0] == "scoring"
        assert policy.decoder.latent_size == 60  # found by name, hash checked


def test_resolve_policy_decodes_a_latent_policy_on_the_humanoid_env(paper_run, tmp_path):
    from football_env.policies import DecodedPolicy, resolve_policy
    from wrappers import NPMPLatentActionParallel

    _, s3 = paper_run
    spec = str(s3 / "best_agent.json")
    env = football_env.parallel_env(walker="humanoid", team_size=2, time_limit=1.0)
    policy = resolve_policy(spec, env, "home_0")
    assert isinstance(policy, DecodedPolicy)
    obs, _ = env.reset(seed=0)
    policy.reset()
    action = policy(obs["home_0"])
    assert action.shape == (56,) and np.all(np.abs(action) <= 1.0)
    latent_env = NPMPLatentActionParallel(env)
    assert resolve_policy(spec, latent_env, "home_0")(obs["home_0"]).shape == (60,)
    # A file whose decoder hash matches no decoder is refused, naming the decoder.
    meta = json.loads((s3 / "best_agent.json").read_text())
    meta["decoder"] = {**meta["decoder"], "sha256": "0" * 64, "path": None}
    from safetensors.numpy import load_file, save_file

    save_file(load_file(str(s3 / "best_agent.safetensors")), str(tmp_path / "odd.safetensors"),
              metadata={"humanoid-football-policy": json.dumps(meta)})
    (tmp_path / "odd.json").write_text(json.dumps(meta))
    with pytest.raises(ValueError, match="npmp_decoder_2019.*sha256 000000000000"):
        resolve_policy(str(tmp_path / "odd.json"), env, "home_0")


def test_the_main_command_plays_the_latent_agent(paper_run):
    _, s3 = paper_run
    env = dict(os.environ, PYTHONPATH=str(REPO), HUMANOID_FOOTBALL_PROGRESS="0")
    out = subprocess.run([sys.executable, "-m", "football_env", "--walker", "humanoid",
                          "--home", str(s3 / "best_agent.json"), "--time-limit", "0.6",
                          "--video", ""], capture_output=True, text=True, env=env, cwd=REPO,
                         timeout=300)
    assert out.returncode == 0, out.stderr
    assert "final score" in out.stdout and "(20 steps" in out.stdout


def test_the_analyses_run_on_the_latent_agent(paper_run, tmp_path, capsys):
    from baselines.analysis import cli
    from baselines.analysis.agent import MPOPolicy
    from baselines.analysis.loading import agent_info, load_agent

    s2, s3 = paper_run
    info = agent_info(str(s3))
    assert info.kind == "policy_file" and info.path.parent == s3 / "policies"
    assert (info.walker, info.team_size) == ("humanoid", 2)
    env = football_env.parallel_env(walker="humanoid", team_size=2)
    agent = load_agent(str(s3), env.observation_space("home_0"), env.action_space("home_0"))
    assert isinstance(agent, MPOPolicy) and agent.channels[0] == "scoring"
    args = ["--agent", str(s3), "--out", str(tmp_path)]
    cli.main(["cpd", *args, "--states", "1", "--replacements", "1"])
    cli.main(["probe", *args, "--episodes", "1", "--kickoffs", "1", "--velocities", "4",
              "--grid", "3"])
    cli.main(["knowledge", *args, "--games", "1", "--time-limit", "1.5", "--horizons", "3",
              "--no-mlp", "--tsne-samples", "20", "--features", "ball_in_away_half",
              "agent_closest_to_ball"])
    cli.main(["prior-kl", *args, "--games", "1", "--time-limit", "1",
              "--prior", f"follow={s2 / 'priors' / 'follow.json'}"])
    capsys.readouterr()
    data = {n: json.loads((tmp_path / f"{n}.json").read_text())
            for n in ("cpd", "probe", "knowledge", "prior_kl")}
    assert all(np.isfinite(v["mean"]) for v in data["cpd"]["summary"].values())
    assert set(data["probe"]["pass_value_correlation"]) == {"passer", "receiver"}
    assert data["knowledge"]["internal_state"] == "recurrent state"
    kl = data["prior_kl"]["priors"]["follow"]
    assert np.isfinite(kl["mean"]) and kl["mean"] > 0
    assert set(data["prior_kl"]["value_means"]) == set(agent.channels)


def test_the_pipeline_runs_stage2_and_stage3_with_the_paper_preset(monkeypatch, tmp_path):
    """The pipeline's Stage 2 and Stage 3 commands, as a user would type them: paper preset
    (shrunk with --tiny), Stage 1's decoder, Stage 2's priors."""
    from baselines import pipeline

    calls = {}
    monkeypatch.setattr("baselines.stage2.cli.main", lambda a: calls.setdefault("s2", a))
    monkeypatch.setattr("baselines.stage3.cli.main", lambda a: calls.setdefault("s3", a))
    priors = pipeline.prior_paths(tmp_path)
    for p in priors:
        p.parent.mkdir(exist_ok=True)
    decoder = shipped_decoder_path("2019")
    with pytest.raises(SystemExit, match="without writing"):  # the stub writes no priors
        pipeline.run_stage2(tmp_path, decoder, tiny=True, preset="paper")
    assert calls["s2"][-3:] == ["--preset", "paper", "--tiny"]
    pipeline.run_stage3(tmp_path, decoder, priors, tiny=True, preset="paper", backend="local",
                        resume=False)
    cfg = stage3_cli.config_from_args(stage3_cli.build_parser().parse_args(calls["s3"]))
    assert (cfg.preset, cfg.walker, cfg.team_size) == ("paper+tiny", "humanoid", 2)
    assert cfg.decoder == str(decoder) and cfg.use_priors and len(cfg.priors) == 4
    assert cfg.mpo["use_lstm"] and cfg.train_time_limit == 1.0


def test_the_humanoid_pool_is_held_out_and_takes_shipped_players(paper_run, monkeypatch,
                                                                  tmp_path):
    """Humanoid Elo is measured against ``random`` plus every trained humanoid player shipped
    in ``football_env/data`` (none today), never the population's own rolling snapshots."""
    import shutil

    from baselines.league import humanoid_pool
    from football_env import policies

    assert humanoid_pool.humanoid_evaluators(2) == ["random"]  # what ships today
    assert not humanoid_pool.snapshots_join_pool("humanoid")
    assert humanoid_pool.snapshots_join_pool("boxhead")
    _, s3 = paper_run
    for suffix in (".json", ".safetensors"):  # ship the run's agent as a frozen player
        shutil.copy(s3 / f"best_agent{suffix}", tmp_path / f"humanoid_gen1{suffix}")
    monkeypatch.setattr(policies, "_DATA", tmp_path)
    monkeypatch.setattr(policies, "SHIPPED", ("humanoid_gen1",))
    assert humanoid_pool.humanoid_evaluators(2) == ["random", "humanoid_gen1"]
    assert humanoid_pool.humanoid_evaluators(1) == ["random"]  # trained 2v2: not for 1v1
    env = football_env.parallel_env(walker="humanoid", team_size=2, time_limit=1.0)
    assert isinstance(policies.resolve_policy("humanoid_gen1", env, "away_0"),
                      policies.DecodedPolicy)


def test_the_recorder_records_a_match_of_the_latent_agent(paper_run, tmp_path, capsys):
    from baselines.analysis import cli
    from baselines.analysis.recording import load_recording

    _, s3 = paper_run
    out = tmp_path / "match.npz"
    cli.main(["record", "--walker", "humanoid", "--home", str(s3 / "best_agent.json"),
              "--time-limit", "0.6", "--out", str(out)])
    capsys.readouterr()
    recording = load_recording(out)
    assert recording.metadata["policies"]["home"] == str(s3 / "best_agent.json")
    assert recording.n_steps >= 20 and recording.n_players == 4


def test_shipped_humanoid_priors_are_used_by_the_paper_preset(paper_run, monkeypatch,
                                                              tmp_path):
    """Once humanoid drill priors ship (``baselines/stage2/data``), ``--preset paper`` uses
    those distilled through its decoder without being told; others are ignored."""
    import shutil

    from baselines.stage2 import shipped
    from baselines.stage3.config import paper

    s2, _ = paper_run
    assert shipped.shipped_drill_priors("npmp_decoder_2019") == []  # none ship today
    for suffix in (".json", ".safetensors"):
        shutil.copy(s2 / "priors" / f"follow{suffix}", tmp_path / f"follow{suffix}")
        shutil.copy(s2 / "priors" / f"follow{suffix}", tmp_path / f"shoot{suffix}")
    meta = json.loads((tmp_path / "shoot.json").read_text())
    (tmp_path / "shoot.json").write_text(json.dumps({**meta, "decoder_sha256": "0" * 64}))
    monkeypatch.setattr(shipped, "shipped_priors_dir", lambda: tmp_path)
    cfg = paper()
    assert cfg.priors == (str(tmp_path / "follow.safetensors"),) and cfg.use_priors
    assert cfg.missing_priors() is None
