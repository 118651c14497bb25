"""The decoder shipped as package data: latent actions work after `pip install`, no path."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest

import drills  # noqa: F401  (registers the drill envs)
import football_env
from wrappers import NPMPLatentAction, NPMPLatentActionParallel
from wrappers.npmp import SHIPPED_DECODERS, NPMPDecoder, shipped_decoder_path

pytest.importorskip("safetensors")


def test_shipped_decoder_is_small_package_data_with_its_provenance():
    path = shipped_decoder_path("2019")
    assert path.exists() and path.stat().st_size < 10_000_000
    decoder = NPMPDecoder.load(path)
    assert decoder.metadata["walker_version"] == "2019" and decoder.latent_size == 60
    assert json.loads(path.with_suffix(".json").read_text()) == decoder.metadata
    provenance = decoder.metadata["provenance"]
    for key in ("clips", "held_out", "config", "command", "code_version", "evaluation"):
        assert provenance[key], key
    assert provenance["command"].startswith("python -m baselines.stage1")
    assert not set(provenance["clips"]) & set(provenance["held_out"])


def test_latent_wrapper_needs_no_path():
    env = NPMPLatentAction(gym.make("HumanoidFollow-v0"))
    assert env.action_space.shape == (60,) and not np.isfinite(env.action_space.high).any()
    env.reset(seed=0)
    env.action_space.seed(0)
    for _ in range(5):
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
    assert np.all(np.abs(info["npmp_action"]) <= 1.0) and np.isfinite(reward)
    env.close()


def test_parallel_latent_wrapper_needs_no_path():
    env = NPMPLatentActionParallel(football_env.parallel_env())
    observations, _ = env.reset(seed=1)
    rng = np.random.default_rng(0)
    for _ in range(3):
        observations, rewards, *_ = env.step(
            {a: rng.standard_normal(60).astype(np.float32) for a in env.agents})
    assert set(observations) == set(env.possible_agents)
    assert all(np.isfinite(r) for r in rewards.values())
    env.close()


def _upright_steps(env, act, seed: int, limit: int = 150) -> int:
    obs, _ = env.reset(seed=seed)
    for step in range(limit):
        obs, _, terminated, truncated, _ = env.step(act(obs))
        if obs["body_height"][0] < 0.54 or terminated or truncated:
            return step
    return limit


def test_random_latents_keep_the_humanoid_up_longer_than_random_joints():
    """The point of the motor prior: random AR(1) intentions through the shipped decoder
    stay upright several times longer than uniform random joint targets (Follow drill,
    fixed seeds; ``python -m baselines.stage1 evaluate`` measures it from football kick-offs)."""
    raw = gym.make("HumanoidFollow-v0")
    latent = NPMPLatentAction(gym.make("HumanoidFollow-v0"))
    alpha = float(latent.decoder.metadata["ar_alpha"])
    rng = np.random.default_rng(0)
    state = {"z": rng.standard_normal(60)}

    def ar1(obs):
        state["z"] = alpha * state["z"] + np.sqrt(1 - alpha ** 2) * rng.standard_normal(60)
        return state["z"].astype(np.float32)

    joints = np.mean([_upright_steps(raw, lambda o: rng.uniform(-1, 1, 56), s)
                      for s in range(4)])
    latents = np.mean([_upright_steps(latent, ar1, s) for s in range(4)])
    assert latents > 2 * joints, (latents, joints)


def test_unshipped_walker_version_gets_a_clear_error():
    with pytest.raises(ValueError, match="no NPMP decoder ships for walker version '2020'"):
        NPMPLatentAction(gym.make("HumanoidFollow-v0", walker_version="2020"))
    assert "2020" not in SHIPPED_DECODERS
