"""The tracking environment: reference initialisation, observations, termination."""

from __future__ import annotations

import numpy as np
import pytest

from baselines.mocap import load_amc_clip
from baselines.stage1.tracking_env import REFERENCE_KEY, TrackingEnv, expert_env


@pytest.fixture(scope="module")
def clip(mocap_dir, kin):
    return load_amc_clip(mocap_dir / "02.asf", mocap_dir / "02_01.amc", kin)


def test_starts_in_reference_pose(clip):
    env = TrackingEnv([clip])
    obs, info = env.reset(seed=0, options={"start_step": 20})
    d = env.scene.data
    assert d.qpos[env.kin.qpos_index] == pytest.approx(clip.qpos[20])
    assert d.qvel[env.kin.qvel_index] == pytest.approx(clip.qvel[20])
    k, per_frame = len(env.ref_steps), 56 + 3 + 3 * len(env.kin.tracking_bodies) + 4 + 15
    assert obs[REFERENCE_KEY].shape == (k * per_frame,)
    assert set(env.proprio_keys) < set(obs)
    # The first reference frame is one step ahead: small joint offsets, root quat near identity.
    first = obs[REFERENCE_KEY][:per_frame]
    assert np.abs(first[:56]).max() < 0.5
    quat = first[56 + 3 + 3 * len(env.kin.tracking_bodies):][:4]
    assert abs(quat[0]) > 0.99


def test_random_starts_and_truncation(clip):
    env = TrackingEnv([clip], min_steps=5)
    starts = {env.reset(seed=s)[1]["step_index"] for s in range(20)}
    assert len(starts) > 5 and max(starts) <= env.last_start
    env.reset(options={"start_step": env.final_step - 2})
    _, _, terminated, truncated, _ = env.step(env.reference_ctrl())
    assert not (terminated or truncated)
    _, _, terminated, truncated, _ = env.step(env.reference_ctrl())
    assert truncated or terminated


def test_drift_terminates_and_lowers_reward(clip):
    env = TrackingEnv([clip], random_start=False)
    env.reset(seed=0)
    _, good, *_ = env.step(env.reference_ctrl())
    env.reset(seed=0)
    rewards, terminated = [], False
    for _ in range(60):
        _, r, terminated, truncated, info = env.step(-np.ones(56))
        rewards.append(r)
        if terminated:
            break
    assert terminated and info["termination_error"] > env.threshold
    assert rewards[0] < good


def test_expert_env_flat_and_residual(clip):
    env = expert_env([clip], residual_scale=0.3, random_start=False)
    obs, _ = env.reset(seed=0)
    assert obs.shape == env.observation_space.shape and obs.ndim == 1
    ref = env.unwrapped.reference_ctrl()
    assert env.action(np.zeros(56)) == pytest.approx(np.clip(ref, -1, 1))
