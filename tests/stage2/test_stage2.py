"""Stage 2: the tiny pipeline writes four priors, resumes, and its priors serve Stage 3."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest

torch = pytest.importorskip("torch")

from baselines.mpo import Learner, MPOConfig  # noqa: E402
from baselines.stage2 import DRILL_IDS, load_prior, prior_path  # noqa: E402
from baselines.stage2.cli import main  # noqa: E402
from baselines.stage2.config import drill_class  # noqa: E402
from tests.npmp_helpers import make_drill_decoder  # noqa: E402


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    folder = tmp_path_factory.mktemp("stage2")
    decoder = make_drill_decoder(folder)
    workdir = folder / "work"
    summary = main(["--workdir", str(workdir), "--decoder", str(decoder), "--tiny",
                    "--no-progress"])
    return workdir, decoder, summary


def test_tiny_writes_four_priors_with_metadata(tiny_run) -> None:
    workdir, decoder, summary = tiny_run
    assert [d["drill"] for d in summary["drills"]] == list(DRILL_IDS)
    for drill, env_id in DRILL_IDS.items():
        path = prior_path(workdir, drill)
        meta = json.loads(path.with_suffix(".json").read_text())
        assert meta["role"] == "drill_prior" and meta["drill"] == drill
        assert meta["action_space"] == "npmp_latent" and meta["action_size"] == 60
        assert len(meta["distillation_losses"]) == 2  # Two seeds in --tiny, best kept.
        assert meta["distillation_loss"] == min(meta["distillation_losses"])
        import drills

        assert tuple(meta["observation_keys"]) == tuple(sorted(
            drills.prior_observation_keys(gym.make(env_id))))
        assert "target_ego_position" not in meta["observation_keys"]
        assert (workdir / drill / "expert.safetensors").exists()
        population = json.loads((workdir / drill / "population.json").read_text())
        assert population["round"] == 2 and all(len(f) == 2 for f in population["fitness"])
        # --tiny keeps the paper's shaping channels: theta^h has each one's alpha and gamma.
        names = drill_class(drill).channels
        assert all(set(h) == {"policy_lr", "critic_lr", *(f"{k}/{c}" for c in names
                                                          for k in ("alpha", "gamma"))}
                   for h in population["hypers"])
        # One PBT evolution per round whose members' fitness differ: the least fit
        # member inherits from the other.
        rounds = [r for r in range(2) if len({f[r] for f in population["fitness"]}) > 1]
        assert [e["round"] for e in population["events"]] == rounds
        for event in population["events"]:
            r = event["round"]
            fit = [f[r] for f in population["fitness"]]
            assert event["child"] == int(np.argmin(fit)) and event["parent"] != event["child"]
            assert population["hypers"][event["child"]]["policy_lr"] > 0
    written = json.loads((workdir / "stage2.json").read_text())
    assert written["decoder_sha256"] and written["config"]["channels"] == "paper"
    for d in written["drills"]:  # the starting channels and theta^h specs are recorded
        assert [c["name"] for c in d["channels"]] == list(drill_class(d["drill"]).channels)
        assert {s["name"] for s in d["pbt"]["specs"]} == set(d["hypers"][0])


def test_rerun_resumes_without_training(tiny_run, monkeypatch) -> None:
    workdir, decoder, _ = tiny_run
    from baselines.mpo.train import Trainer

    mtimes = {d: prior_path(workdir, d).stat().st_mtime_ns for d in DRILL_IDS}
    monkeypatch.setattr(Trainer, "train", lambda *a, **k: pytest.fail("retrained"))
    main(["--workdir", str(workdir), "--decoder", str(decoder), "--tiny", "--no-progress",
          "--drills", "follow"])
    assert prior_path(workdir, "follow").stat().st_mtime_ns == mtimes["follow"]


def test_priors_load_for_stage3_and_regularise_a_learner(tiny_run, tmp_path) -> None:
    workdir, decoder, _ = tiny_run
    priors = [load_prior(prior_path(workdir, d), decoder=decoder) for d in DRILL_IDS]
    import drills  # noqa: F401

    env = gym.make("HumanoidDribble-v0", time_limit=1.0)  # Its observation has every key.
    obs, _ = env.reset(seed=0)
    seq = {k: torch.as_tensor(np.stack([v] * 6)).reshape(3, 2, *v.shape) for k, v in obs.items()}
    for prior in priors:
        mean, std = prior(seq)
        assert mean.shape == std.shape == (3, 2, 60) and torch.all(std > 0)
    latent = gym.spaces.Box(-np.inf, np.inf, (60,), np.float32)
    cfg = MPOConfig(use_lstm=False, encoder_sizes=(16,), policy_head_sizes=(16,),
                    critic_head_sizes=(16,), prior_kl_lambda=0.1, sequence_length=2,
                    batch_size=2, num_samples=3)
    learner = Learner(env.observation_space, latent, cfg, priors=priors)
    L = cfg.stored_length
    batch = {f"obs/{k}": np.repeat(np.stack([obs[k]] * L)[None], 2, 0) for k in obs}
    batch.update(action=np.zeros((2, L, 60), np.float32), log_prob=np.zeros((2, L), np.float32),
                 reward=np.zeros((2, L, 1), np.float32), discount=np.ones((2, L), np.float32),
                 valid=np.ones((2, L), np.float32))
    stats = learner.step(batch)
    assert np.isfinite(stats["prior_kl"]) and stats["prior_kl"] > 0
    other = make_drill_decoder(tmp_path, seed=1, name="other")
    with pytest.raises(ValueError, match="decoder sha256"):
        load_prior(prior_path(workdir, "follow"), decoder=other)


def test_numpy_and_torch_priors_agree(tiny_run) -> None:
    from baselines.policy import load_policy

    workdir, _, _ = tiny_run
    path = prior_path(workdir, "shoot")
    torch_prior, numpy_prior = load_prior(path), load_policy(path)
    rng = np.random.default_rng(0)
    obs = {k: rng.standard_normal(s).astype(np.float32) for k, s in numpy_prior.shapes.items()}
    mean, std = torch_prior({k: torch.as_tensor(v)[None, None] for k, v in obs.items()})
    dist, _ = numpy_prior.distribution(obs, ())
    np.testing.assert_allclose(dist.mean, mean[0, 0].numpy(), atol=1e-5)
    np.testing.assert_allclose(dist.std, std[0, 0].numpy(), atol=1e-5)


def test_boxhead_trains_on_raw_actions_and_resumes(tmp_path) -> None:
    args = ["--workdir", str(tmp_path), "--tiny", "--walker", "boxhead", "--drills", "follow",
            "--no-progress"]
    main([*args, "--rounds", "1"])  # As if stopped after round 1 ...
    summary = main(args)  # ... the rerun trains round 2 only, from the checkpoints.
    population = json.loads((tmp_path / "follow" / "population.json").read_text())
    assert population["round"] == 2 and all(len(f) == 2 for f in population["fitness"])
    meta = json.loads(prior_path(tmp_path, "follow").with_suffix(".json").read_text())
    assert meta["action_space"] == "joints" and meta["action_size"] == 3
    assert meta["decoder_sha256"] is None and meta["walker"] == "boxhead"
    assert summary["drills"][0]["env_steps"] == 2 * 2 * 40


def test_humanoid_without_decoder_uses_the_shipped_one(tmp_path, monkeypatch) -> None:
    from baselines.stage2 import run as stage2_run
    from baselines.stage2.config import tiny_config
    from baselines.stage2.priors import file_sha256
    from wrappers.npmp import shipped_decoder_path

    seen = []
    monkeypatch.setattr(stage2_run, "run_drill",
                        lambda drill, config, workdir, decoder, sha, log: seen.append(
                            (decoder, sha)) or {"drill": drill})
    summary = stage2_run.run_stage2(tiny_config(), tmp_path, None, show_progress=False)
    shipped = shipped_decoder_path("2019")
    assert summary["decoder"] == str(shipped) and summary["walker"] == "humanoid"
    assert seen and all(d == shipped and sha == file_sha256(shipped) for d, sha in seen)


def test_cli_refuses_bad_decoder_choices(tmp_path) -> None:
    with pytest.raises(SystemExit, match="BoxHead has no NPMP decoder"):
        main(["--workdir", str(tmp_path), "--tiny", "--walker", "boxhead", "--decoder", "x"])
    with pytest.raises(SystemExit, match="not found"):
        main(["--workdir", str(tmp_path), "--tiny", "--decoder", str(tmp_path / "none")])
