"""The tiny Stage 1 pipeline end to end on two real CMU clips (about half a minute)."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest

import drills  # noqa: F401  (registers the drill ids)
from baselines.stage1.cli import main
from baselines.stage1.rollouts import read_rollouts
from football_env.gl import rendering_problem
from wrappers import NPMPDecoder, NPMPLatentAction


def test_tiny_pipeline(mocap_dir, tmp_path, capsys):
    work = tmp_path / "stage1"
    args = ["--tiny", "--workdir", str(work), "--mocap", str(mocap_dir)]
    assert main(["all", *args]) == 0
    out = capsys.readouterr().out
    assert "mean fraction of snippet tracked" in out and "upright time ratio" in out
    for name in ("clips.npz", "experts/02_01.zip", "experts/02_01.safetensors",
                 "experts/02_03.json", "rollouts.h5",
                 "npmp/npmp.pt", "npmp/decoder.safetensors", "npmp/decoder.json",
                 "evaluation.json", "evaluation.png"):
        assert (work / name).exists(), name

    attrs, rollouts = read_rollouts(work / "rollouts.h5")
    # 2 snippets x 3 expert rollouts, then the preset's DAgger round on the training snippet
    assert len(rollouts) == 2 * 3 + 3 and attrs["walker_version"] == "2019"
    assert attrs["dagger_rounds"] == 1
    assert sum(attrs["proprio_sizes"]) == rollouts[0].proprio.shape[1]
    for r in rollouts:
        assert len(r.action) == len(r.proprio) == len(r.reference) >= 1
        assert np.all(np.abs(r.action) <= 1.0)
        assert not np.allclose(r.action, r.applied_action)  # noise (or the NPMP) acted

    meta = json.loads((work / "npmp/decoder.json").read_text())
    assert meta["latent_size"] == 60 and meta["control_timestep"] == 0.03
    assert meta["proprio_keys"] == attrs["proprio_keys"]
    provenance = meta["provenance"]
    held = json.loads((work / "npmp/holdout.json").read_text())
    assert sorted(provenance["clips"] + provenance["held_out"]) == sorted(
        {r.snippet for r in rollouts})
    assert provenance["held_out"] == held and provenance["config"]["walker_version"] == "2019"
    assert provenance["dagger_rounds"] == 1 and meta["steps"] == 160
    assert provenance["command"].startswith("python -m baselines.stage1")
    assert provenance["code_version"]
    if rendering_problem() is None:
        for video in ("decoder_tracking.mp4", "random_latents.mp4"):
            data = (work / video).read_bytes()
            assert data[4:8] == b"ftyp" and len(data) > 1000, video
    else:  # no offscreen GL here: the run still finishes and says why there is no video
        assert "videos not written: " in out
    evaluation = json.loads((work / "evaluation.json").read_text())
    assert {r["split"] for r in evaluation["tracking"]} == {"train", "held-out"}
    for row in evaluation["tracking"]:
        assert 0.0 <= row["npmp_fraction"] <= 1.0 and 0.0 <= row["expert_fraction"] <= 1.0
        assert 0.0 < row["hold_fraction"] <= 1.0  # the hold-pose baseline of the same run
    assert "hold" in out and "mean" in out
    png = (work / "evaluation.png").read_bytes()
    assert png.startswith(b"\x89PNG\r\n\x1a\n") and len(png) > 10_000
    assert set(evaluation["random"]) == {"random_latents", "random_joints"}

    # Resuming: the budget is spent, so experts and NPMP are not retrained.
    before = json.loads((work / "experts/02_01.json").read_text())["timesteps"]
    mtime = (work / "npmp/npmp.pt").stat().st_mtime_ns
    assert main(["track", *args]) == 0
    assert json.loads((work / "experts/02_01.json").read_text())["timesteps"] == before
    assert main(["distill", *args]) == 0
    history = json.loads(__import__("torch").load(work / "npmp/npmp.pt",
                                                  weights_only=True)["history"])
    assert history[-1]["step"] == 160 and (work / "npmp/npmp.pt").stat().st_mtime_ns >= mtime

    # Shipping: the evaluated decoder, its provenance extended by the measured means, loads
    # in the latent wrapper.
    shipped = tmp_path / "shipped" / "npmp_decoder_2019.safetensors"
    assert main(["ship", *args, "--out", str(shipped)]) == 0
    decoder = NPMPDecoder.load(shipped)
    summary = decoder.metadata["provenance"]["evaluation"]
    assert summary["train"]["snippets"] + summary["held-out"]["snippets"] == len(
        evaluation["tracking"])
    assert summary["random_latents"] == evaluation["random"]["random_latents"]
    assert json.loads(shipped.with_suffix(".json").read_text()) == decoder.metadata
    env = NPMPLatentAction(gym.make("HumanoidFollow-v0"), decoder=shipped)
    env.reset(seed=0)
    assert env.step(np.zeros(60, np.float32))[0]["joints_pos"].shape == (56,)
    env.close()

    # One more DAgger round by hand: the NPMP in the loop acts, the experts label; appended,
    # then distilled further. The evaluation is then stale, so shipping waits for a new one.
    before_rollouts = len(rollouts)
    assert main(["dagger", *args]) == 0
    attrs, rollouts = read_rollouts(work / "rollouts.h5")
    added = rollouts[before_rollouts:]
    assert attrs["dagger_rounds"] == 2 and len(added) == 3  # the training snippet only
    assert {r.snippet for r in added}.isdisjoint(held)
    assert main(["distill", *args, "--distill-steps", "170"]) == 0
    meta = json.loads((work / "npmp/decoder.json").read_text())
    assert meta["provenance"]["dagger_rounds"] == 2
    with pytest.raises(SystemExit, match="did not measure the current"):
        main(["ship", *args, "--out", str(shipped)])


def test_command_line_overrides_reach_the_npmp_config():
    from baselines.stage1.cli import _config, build_parser

    def config(*flags):
        return _config(build_parser().parse_args(["distill", "--workdir", "w", "--preset",
                                                  "recipe", *flags]))

    cfg = config("--beta", "0.1", "--distill-steps", "7")
    assert (cfg.npmp.beta, cfg.npmp.steps) == (0.1, 7)
    assert config().npmp.beta == 0.01  # the preset's
