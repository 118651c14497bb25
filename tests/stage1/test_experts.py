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


@pytest.mark.parametrize("normalise", [False, True], ids=["raw", "normalised"])
def test_killed_and_resumed_expert_equals_uninterrupted(snippet, tmp_path, normalise):
    # The normalised case also keeps the best policy evaluated every 128 steps.
    cfg = _config(normalize_observations=normalise, normalize_rewards=normalise,
                  select_every=128 if normalise else 0)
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
    assert resumed["selected_timesteps"] == full["selected_timesteps"]
    if normalise:  # the running statistics resume too
        np.testing.assert_array_equal(a.obs_mean, b.obs_mean)
        np.testing.assert_array_equal(a.obs_inv_std, b.obs_inv_std)


@pytest.mark.parametrize("normalise", [False, True], ids=["raw", "normalised"])
def test_shared_expert_file_matches_sb3_and_needs_no_pickle(snippet, tmp_path, normalise):
    from stable_baselines3 import PPO

    cfg = _config(timesteps=128, normalize_observations=normalise)
    record = train_expert(snippet, cfg, tmp_path)
    meta = json.loads((tmp_path / f"{snippet.name}.json").read_text())
    assert meta["format"] == "humanoid-football/stage1-expert/2"
    assert meta["timesteps"] == record["timesteps"] == 128 and meta["hidden"] == [16, 16]
    assert meta["obs_clip"] == (10.0 if normalise else None)
    expert = load_expert(tmp_path, snippet.name)
    sb3 = PPO.load(tmp_path / f"{snippet.name}.zip", device="cpu")
    state = getattr(sb3, "obs_norm_state", None)
    assert (state is not None) == normalise

    def sb3_policy(obs):
        if normalise:
            rms = state["obs_rms"]
            obs = np.clip((obs - rms["mean"]) / np.sqrt(rms["var"] + 1e-8), -10, 10)
        return sb3.predict(obs.astype(np.float32), deterministic=True)[0]

    env = make_env(snippet, cfg)
    obs, _ = env.reset(seed=0)
    for _ in range(5):
        ours = expert.predict(obs)[0]
        np.testing.assert_allclose(ours, sb3_policy(obs), atol=1e-4)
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


def test_version_1_expert_file_still_loads(snippet, tmp_path):
    """Experts written before observation normalisation (format /1, no obs tensors) load."""
    from safetensors import safe_open
    from safetensors.numpy import save_file

    train_expert(snippet, _config(timesteps=128), tmp_path)
    path = tmp_path / f"{snippet.name}.safetensors"
    with safe_open(str(path), framework="numpy") as f:
        meta, tensors = json.loads(f.metadata()["expert"]), {k: f.get_tensor(k) for k in f.keys()}
    meta["format"] = "humanoid-football/stage1-expert/1"
    del meta["obs_clip"]
    old = tmp_path / "old.safetensors"
    save_file(tensors, str(old), metadata={"expert": json.dumps(meta)})
    obs = np.ones(meta["observation_size"], np.float32)
    np.testing.assert_array_equal(ExpertPolicy.load(old)(obs), ExpertPolicy.load(path)(obs))


def test_selection_keeps_the_best_evaluated_policy(snippet, tmp_path):
    from stable_baselines3 import PPO

    from baselines.stage1.experts import tracked_fraction

    cfg = _config(timesteps=640, select_every=128, learning_rate=3e-3)
    record = train_expert(snippet, cfg, tmp_path)
    assert record["timesteps"] == 640 and record["selected_timesteps"] % 128 == 0
    meta = json.loads((tmp_path / f"{snippet.name}.json").read_text())
    assert meta["selected_timesteps"] == record["selected_timesteps"]
    assert meta["tracked_fraction"] == record["tracked_fraction"]
    # The exported policy scores what the record says; the last policy scores no better.
    env = make_env(snippet, cfg, random_start=False)
    kept = tracked_fraction(load_expert(tmp_path, snippet.name), env, 1, cfg.seed)[0]
    assert kept == pytest.approx(record["tracked_fraction"])
    last = PPO.load(tmp_path / f"{snippet.name}.zip", device="cpu")
    final = tracked_fraction(lambda o: last.predict(o, deterministic=True)[0], env, 1, cfg.seed)
    assert final[0] <= record["tracked_fraction"]


def test_training_stops_once_the_kept_policy_reaches_the_target(snippet, tmp_path):
    # Any policy reaches 0.0: the initial one (zero residual) is kept and nothing is trained,
    # also when the command is run again.
    cfg = _config(timesteps=512, select_every=128, stop_at_fraction=0.0)
    first = train_expert(snippet, cfg, tmp_path)
    assert first["timesteps"] == first["selected_timesteps"] == 0
    again = train_expert(snippet, cfg, tmp_path)
    assert again["timesteps"] == 0 and again["tracked_fraction"] == first["tracked_fraction"]
    # An unreachable target trains the whole budget.
    full = train_expert(snippet, replace(cfg, track=replace(cfg.track, stop_at_fraction=1.1)),
                        tmp_path / "full")
    assert full["timesteps"] == 512


def test_recipe_preset_from_the_command_line():
    from baselines.stage1.cli import _config, build_parser

    cfg = _config(build_parser().parse_args(["track", "--preset", "recipe"]))
    t = cfg.track
    assert cfg.data.max_seconds == 2.5 and cfg.data.clips == () and cfg.walker_version == "2019"
    assert t.timesteps % (t.n_envs * t.n_steps) == 0  # the budget is whole rollouts
    assert t.normalize_observations and t.select_every and t.stop_at_fraction == 0.95


def test_a_resume_checkpoint_this_user_did_not_write_is_refused_unopened(snippet, tmp_path):
    """An SB3 ``.zip`` copied from someone else (here: a pickle that would write a marker
    file when unpickled) is refused before ``PPO.load`` opens it, naming the file."""
    import pickle
    import zipfile

    marker = tmp_path / "pwned"

    class Payload:
        def __reduce__(self):
            return (open, (str(marker), "w"))

    path = tmp_path / f"{snippet.name}.zip"
    with zipfile.ZipFile(path, "w") as z:
        z.writestr("data", pickle.dumps(Payload()))
    with pytest.raises(ValueError, match=rf"{snippet.name}\.zip: not signed by this user's key"
                                         r".*delete it to train expert"):
        train_expert(snippet, _config(timesteps=128), tmp_path)
    assert not marker.exists()
    # a checkpoint of this user's own run resumes (test_killed_and_resumed_... checks exactly)
    path.unlink()
    train_expert(snippet, _config(timesteps=128), tmp_path)
    train_expert(snippet, _config(timesteps=256), tmp_path)
