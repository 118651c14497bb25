"""Stage 1 evaluation: the random-joint baseline (from football kick-offs) does not depend on
the decoder."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from baselines.mocap import cut_snippets, dm_control_test_file, load_hdf5_clips
from baselines.stage1.config import tiny
from baselines.stage1.evaluate import compare_random
from baselines.stage1.tracking_env import TrackingEnv

torch = pytest.importorskip("torch")


def _decoder(tmp_path, env, latent_size, name):
    from baselines.npmp.export import decoder_metadata, save_decoder
    from baselines.npmp.model import NPMP

    keys = list(env.proprio_keys)
    sizes = [int(np.prod(env.observation_space[k].shape)) for k in keys]
    torch.manual_seed(latent_size)
    model = NPMP(sum(sizes), 10, 56, latent_size=latent_size, encoder_hidden=(8,),
                 decoder_hidden=(16,))
    path = tmp_path / f"{name}.safetensors"
    save_decoder(model, path, decoder_metadata(model, keys, sizes, env.walker_version,
                                               env.control_timestep))
    return path


def test_random_joint_baseline_is_independent_of_the_decoder(kin, tmp_path):
    clip = load_hdf5_clips(dm_control_test_file(), kin.joint_names, dt=0.03)[0]
    snippets = cut_snippets(clip, 1.0, 2.0)[:1]
    cfg = tiny()
    cfg.eval = replace(cfg.eval, random_episodes=2, max_steps=15)
    env = TrackingEnv(snippets, walker_version=cfg.walker_version, min_steps=1)
    small = compare_random(cfg, _decoder(tmp_path, env, 4, "small"))
    large = compare_random(cfg, _decoder(tmp_path, env, 60, "large"))
    assert small["random_joints"] == large["random_joints"]
    assert small["random_latents"] != large["random_latents"]
    assert small["random_joints"]["players"] == 2 * cfg.eval.random_episodes  # 1v1 kick-offs


def test_evaluation_picture_needs_only_the_json(tmp_path):
    pytest.importorskip("matplotlib")
    from baselines.stage1.plots import plot_evaluation

    rows = [{"snippet": f"s{i}", "split": split, "expert_fraction": 0.9, "npmp_fraction": 0.7,
             "hold_fraction": 0.5} for i, split in enumerate(("train", "train", "held-out"))]
    random = {"random_latents": {"upright_seconds": 3.0, "distance_m": 1.5},
              "random_joints": {"upright_seconds": 0.5, "distance_m": 0.4}}
    plot_evaluation({"tracking": rows, "random": random}, tmp_path / "e.png")
    assert (tmp_path / "e.png").read_bytes().startswith(b"\x89PNG")
    assert not list(tmp_path.glob("*.tmp*"))  # written atomically
