"""Stage 1 experts: exact resumes at rollout boundaries and the shareable, pickle-free format."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest

from baselines.mocap import cut_snippets, dm_control_test_file, load_hdf5_clips
from baselines.stage1.config import tiny
from baselines.stage1.experts import ExpertPolicy, load_expert, make_env, train_expert

torch = pytest.importorskip("torch")
pytest.importorskip("stable_baselines3")


@pytest.fixture(scope="module")
def snippet(kin):
    """A 1-2 s snippet of dm_control's own test trajectory (no CMU download needed)."""
    clip = load_hdf5_clips(dm_control_test_file(), kin.joint_names, dt=0.03)[0]
    return cut_snippets(clip, 1.0, 2.0)[0]


def _config(**track):
    cfg = tiny()
    cfg.walker_version = "2019"
    settings = dict(timesteps=512, n_steps=128, batch_size=64, n_epochs=2, net_arch=(16, 16),
                    checkpoint_every=128, eval_episodes=1)
    cfg.track = replace(cfg.track, **{**settings, **track})
    return cfg


class Killed(Exception):
    pass


def test_killed_and_resumed_expert_equals_uninterrupted(snippet, tmp_path):
    cfg = _config()
    full = train_expert(snippet, cfg, tmp_path / "full")

    def kill(model):
        if model.num_timesteps == 300:  # mid third rollout; last checkpoint at 256
            raise Killed

    with pytest.raises(Killed):
        train_expert(snippet, cfg, tmp_path / "run", callback=kill)
    resumed = train_expert(snippet, cfg, tmp_path / "run")
    assert resumed["timesteps"] == full["timesteps"] == 512
    assert resumed["updates"] == full["updates"] == 4 * 2  # 4 rollouts x 2 epochs
    a = ExpertPolicy.load(tmp_path / "full" / f"{snippet.name}.safetensors")
    b = ExpertPolicy.load(tmp_path / "run" / f"{snippet.name}.safetensors")
    for (wa, ba), (wb, bb) in zip(a.layers, b.layers, strict=True):
        np.testing.assert_array_equal(wa, wb)
        np.testing.assert_array_equal(ba, bb)
    assert resumed["tracked_fraction"] == full["tracked_fraction"]


def test_shared_expert_file_matches_sb3_and_needs_no_pickle(snippet, tmp_path):
    from stable_baselines3 import PPO

    cfg = _config(timesteps=128)
    record = train_expert(snippet, cfg, tmp_path)
    meta = json.loads((tmp_path / f"{snippet.name}.json").read_text())
    assert meta["format"] == "humanoid-football/stage1-expert/1"
    assert meta["timesteps"] == record["timesteps"] == 128 and meta["hidden"] == [16, 16]
    expert = load_expert(tmp_path, snippet.name)
    sb3 = PPO.load(tmp_path / f"{snippet.name}.zip", device="cpu")
    env = make_env(snippet, cfg)
    obs, _ = env.reset(seed=0)
    for _ in range(5):
        ours = expert.predict(obs)[0]
        np.testing.assert_allclose(ours, sb3.predict(obs, deterministic=True)[0], atol=1e-5)
        obs = env.step(ours)[0]
    # The rollout/evaluation loader reads only the safetensors file.
    (tmp_path / f"{snippet.name}.zip").unlink()
    assert load_expert(tmp_path, snippet.name).metadata["walker_version"] == "2019"


def test_corrupt_expert_file_names_file_and_tensor(snippet, tmp_path):
    from safetensors import safe_open
    from safetensors.numpy import save_file

    train_expert(snippet, _config(timesteps=128), tmp_path)
    path = tmp_path / f"{snippet.name}.safetensors"
    with safe_open(str(path), framework="numpy") as f:
        header, tensors = f.metadata(), {k: f.get_tensor(k) for k in f.keys()}
    tensors["layers.1.weight"][0, 0] = np.inf
    bad = tmp_path / "bad.safetensors"
    save_file(tensors, str(bad), metadata=header)
    with pytest.raises(ValueError, match=r"bad.safetensors: tensor 'layers.1.weight' has "
                                         "non-finite"):
        ExpertPolicy.load(bad)
