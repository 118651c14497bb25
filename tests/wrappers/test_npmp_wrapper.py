"""NPMP latent-action wrappers: shapes, batching, decoding, metadata refusal."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest

import drills  # noqa: F401  (registers the drill envs)
import football_env
from wrappers import NPMPDecoder, NPMPLatentAction, NPMPLatentActionParallel

torch = pytest.importorskip("torch")


def _proprio_layout():
    env = football_env.parallel_env()
    space = env.observation_space("home_0")
    from football_env.observations import proprioception_keys

    keys = list(proprioception_keys(env.game.scene))
    return keys, [int(np.prod(space[k].shape)) for k in keys]


def make_decoder(tmp_path, walker_version="2019", control_timestep=0.03, name="decoder"):
    from baselines.npmp.export import decoder_metadata, save_decoder
    from baselines.npmp.model import NPMP

    keys, sizes = _proprio_layout()
    torch.manual_seed(0)
    model = NPMP(sum(sizes), 10, 56, latent_size=60, encoder_hidden=(16,),
                 decoder_hidden=(32, 32, 32))
    path = tmp_path / f"{name}.safetensors"
    save_decoder(model, path, decoder_metadata(model, keys, sizes, walker_version,
                                               control_timestep))
    return path, model


def test_decoder_file_matches_torch(tmp_path):
    path, model = make_decoder(tmp_path)
    decoder = NPMPDecoder.load(path)
    meta = json.loads(path.with_suffix(".json").read_text())
    assert meta["latent_size"] == 60 and meta["walker_version"] == "2019"  # the env default
    assert decoder.metadata == meta
    rng = np.random.default_rng(0)
    x = rng.standard_normal((3, sum(decoder.proprio_sizes))).astype(np.float32)
    z = rng.standard_normal((3, 60)).astype(np.float32)
    with torch.no_grad():
        expected = model.decode(torch.from_numpy(x), torch.from_numpy(z)).numpy()
    assert decoder(x, z) == pytest.approx(expected, abs=1e-5)


def test_gym_wrapper_on_drill(tmp_path):
    path, _ = make_decoder(tmp_path)
    env = NPMPLatentAction(gym.make("HumanoidFollow-v0"), path)
    assert env.action_space.shape == (60,)
    obs, _ = env.reset(seed=0)
    z = env.action_space.sample()
    obs2, reward, terminated, truncated, info = env.step(z)
    controls = info["npmp_action"]
    assert controls.shape == (56,) and np.all(np.abs(controls) <= 1.0)
    expected = env.decoder(env.decoder.flatten(obs)[None], z[None])[0]
    assert controls == pytest.approx(expected)
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(56))


def test_single_agent_football(tmp_path):
    path, _ = make_decoder(tmp_path)
    env = NPMPLatentAction(gym.make("HumanoidFootball-v0"), path)
    env.reset(seed=1)
    assert env.step(np.zeros(60, np.float32))[4]["npmp_action"].shape == (56,)


def test_parallel_wrapper_batches_all_agents(tmp_path, monkeypatch):
    path, _ = make_decoder(tmp_path)
    env = NPMPLatentActionParallel(football_env.parallel_env(), path)
    observations, _ = env.reset(seed=0)
    assert all(env.action_space(a).shape == (60,) for a in env.possible_agents)
    calls = []
    original = NPMPDecoder.__call__

    def counting(self, proprio, z):
        calls.append(proprio.shape[0])
        return original(self, proprio, z)

    monkeypatch.setattr(NPMPDecoder, "__call__", counting)
    rng = np.random.default_rng(0)
    actions = {a: rng.standard_normal(60).astype(np.float32) for a in env.agents}
    sent = {}
    inner_step = env.env.step
    monkeypatch.setattr(env.env, "step", lambda acts: (sent.update(acts), inner_step(acts))[1])
    out = env.step(actions)
    assert calls == [4]  # one batched forward pass for the four players
    for a, z in actions.items():
        single = original(env.decoder, env.decoder.flatten(observations[a])[None], z[None])[0]
        assert sent[a] == pytest.approx(single, abs=1e-5)
    assert set(out[0]) == set(env.possible_agents)


def test_refuses_mismatched_metadata(tmp_path):
    wrong_walker, _ = make_decoder(tmp_path, walker_version="2020", name="w")
    with pytest.raises(ValueError, match="walker version '2020'"):
        NPMPLatentAction(gym.make("HumanoidFollow-v0"), wrong_walker)
    wrong_dt, _ = make_decoder(tmp_path, control_timestep=0.025, name="dt")
    with pytest.raises(ValueError, match="control timestep"):
        NPMPLatentActionParallel(football_env.parallel_env(), wrong_dt)
    good, _ = make_decoder(tmp_path, name="good")
    with pytest.raises(ValueError, match="Dict observation"):
        NPMPLatentAction(gym.make("HumanoidFootball-v0", flatten_observations=True), good)


def test_rejects_non_decoder_file(tmp_path):
    from safetensors.numpy import save_file

    path = tmp_path / "other.safetensors"
    save_file({"w": np.zeros(3, np.float32)}, str(path))
    with pytest.raises(ValueError, match="not an NPMP decoder"):
        NPMPDecoder.load(path)
    with pytest.raises(FileNotFoundError):
        NPMPDecoder.load(tmp_path / "missing.safetensors")


def test_wrappers_import_without_torch():
    import subprocess
    import sys

    code = "import sys, wrappers; assert 'torch' not in sys.modules, 'torch imported'"
    subprocess.run([sys.executable, "-c", code], check=True)
