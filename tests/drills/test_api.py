"""Gymnasium / Stable-Baselines3 API conformance, determinism, pickling, bad input."""

from __future__ import annotations

import pickle
import warnings

import gymnasium as gym
import numpy as np
import pytest

import drills
from football_env.observations import ARENA_KEYS, BALL_KEYS
from football_env.rewards import channels_in
from tests.drills.helpers import ZERO


def make(drill_id: str, **kwargs) -> gym.Env:
    return gym.make(drill_id, **kwargs).unwrapped


def test_gymnasium_and_sb3_check_env(drill_id):
    from gymnasium.utils.env_checker import check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    env = make(drill_id)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # any checker warning fails the test, except that
        warnings.filterwarnings("ignore", message=".*infinity")  # observations are unbounded
        check_env(env, skip_render_check=True)
        sb3_check_env(env, warn=True)
    env.close()


def rollout(env: gym.Env, seed: int, steps: int) -> list:
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    out = [obs]
    for _ in range(steps):
        obs, reward, terminated, truncated, info = env.step(rng.uniform(-1, 1, 56))
        out.append((obs, reward, terminated, truncated, channels_in(info)))
        if terminated or truncated:
            obs, _ = env.reset()
            out.append(obs)
    return out


def assert_same(a, b) -> None:
    if isinstance(a, dict):
        assert a.keys() == b.keys()
        for k in a:
            assert_same(a[k], b[k])
    elif isinstance(a, (tuple, list)):
        for x, y in zip(a, b, strict=True):
            assert_same(x, y)
    else:
        np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("drill_id", ["HumanoidDribble-v0", "HumanoidShoot-v0"])
def test_seeded_rollouts_repeat_exactly(drill_id):
    a, b = make(drill_id), make(drill_id)
    assert_same(rollout(a, 7, 400), rollout(b, 7, 400))  # crosses at least one reset
    a.reset(seed=8)
    b.reset(seed=7)
    assert not np.array_equal(a.player_xy(), b.player_xy())  # the seed matters


def test_pickle_mid_episode_continues_identically(drill_id):
    env = make(drill_id)
    env.reset(seed=3)
    rng = np.random.default_rng(0)
    for _ in range(25):
        env.step(rng.uniform(-1, 1, 56))
    clone = pickle.loads(pickle.dumps(env))
    actions = rng.uniform(-1, 1, (20, 56))
    for action in actions:
        first, second = env.step(action), clone.step(action)
        assert_same(first[:4], second[:4])
        assert channels_in(first[4]) == channels_in(second[4])
        if first[2] or first[3]:
            break
    # the episode rng travels too: the next resets agree
    assert_same(env.reset()[0], clone.reset()[0])


def test_bad_actions_raise_and_out_of_range_is_clipped(shoot):
    shoot.reset(seed=0)
    with pytest.raises(ValueError, match=r"shape \(56,\)"):
        shoot.step(np.zeros(55))
    with pytest.raises(ValueError, match="NaN or inf"):
        shoot.step(np.full(56, np.nan))
    with pytest.raises(ValueError, match="numeric"):
        shoot.step(["a"] * 56)
    a, b = drills.ShootEnv(), drills.ShootEnv()
    a.reset(seed=2), b.reset(seed=2)
    big = np.linspace(-5, 5, 56)
    assert_same(a.step(big)[0], b.step(np.clip(big, -1, 1))[0])
    assert a._observe()["prev_action"].max() == 1.0


def test_config_keywords_are_validated():
    assert drills.FollowEnv(time_limit=1.5).max_steps == 50
    with pytest.raises(TypeError, match="unexpected keyword argument 'target_sped'"):
        gym.make("HumanoidFollow-v0", target_sped=(0.0, 1.0))
    with pytest.raises(ValueError, match="target_speed"):
        drills.FollowEnv(target_speed=(2.0, 1.0))
    with pytest.raises(ValueError, match="touch_budget"):
        drills.ShootEnv(touch_budget=0)
    with pytest.raises(ValueError, match="render_mode"):
        drills.ShootEnv(render_mode="video")


def test_sampled_pitch_changes_per_episode():
    env = drills.ShootEnv(pitch_half_size=None)
    sizes = {env.reset(seed=s) and env.pitch.half_length for s in range(4)}
    assert len(sizes) == 4
    assert all(11.5 - 1e-6 <= L <= 21.6 + 1e-6 for L in sizes)


def test_physics_instability_truncates_with_finite_observation(kick):
    kick.reset(seed=0)
    s = kick.scene
    s.data.qvel[s.joint_qvel[0]] = 1e12
    obs, reward, terminated, truncated, info = kick.step(ZERO)
    assert truncated and not terminated and info["physics_unstable"] is True
    assert all(np.isfinite(v).all() for v in obs.values()) and np.isfinite(reward)


EXPECTED_PRIOR_CONTEXT = {
    "HumanoidFollow-v0": (),
    "HumanoidDribble-v0": BALL_KEYS,
    "HumanoidShoot-v0": BALL_KEYS,
    "HumanoidKickToTarget-v0": BALL_KEYS,
}


def test_prior_observation_keys(drill_id):
    env = make(drill_id)
    keys = drills.prior_observation_keys(drill_id)
    assert keys == env.proprio_keys + EXPECTED_PRIOR_CONTEXT[drill_id]
    assert drills.prior_observation_keys(env) == keys
    assert not any(k.startswith("target") for k in keys)
    assert not set(ARENA_KEYS) & set(keys)  # never the goal (shoot) or the pitch
    if drill_id == "HumanoidShoot-v0":
        assert set(ARENA_KEYS) <= set(env.observation_space.spaces)
    wrapped = drills.PriorObservation(env)
    obs, _ = wrapped.reset(seed=0)
    assert set(obs) == set(keys) == set(wrapped.observation_space.spaces)
    assert tuple(obs) == tuple(wrapped.observation_space.spaces)  # gymnasium's sorted order
    assert wrapped.observation_space.contains(obs)
    obs, *_ = wrapped.step(ZERO)
    assert set(obs) == set(keys)


def test_prior_keys_of_a_non_drill_raise():
    with pytest.raises(TypeError, match="not a drill"):
        drills.prior_observation_keys(gym.make("CartPole-v1"))


def test_rgb_render_shows_the_target(offscreen):
    env = drills.FollowEnv(render_mode="rgb_array", render_width=320, render_height=240)
    try:
        env.reset(seed=0)
        env.target_start = env.player_xy() + np.array([1.5, 0.0])
        env.target_velocity = np.zeros(2)
        frame = env.render()
        s = env.scene
        plain = env._renderer.render(s.data, s.pitch.half_length, s.pitch.half_width)
    finally:
        env.close()
    assert frame.shape == (240, 320, 3) and frame.dtype == np.uint8
    changed = np.any(frame != plain, axis=-1)
    assert changed.sum() > 20
    red = frame[changed].astype(int)
    assert np.mean(red[:, 0] - red[:, 2]) > 30  # the target marker is red


def test_reset_info_carries_every_step_key_with_the_same_types(drill_id):
    env = make(drill_id)
    _, reset_info = env.reset(seed=0)
    _, _, _, _, step_info = env.step(ZERO)
    assert list(reset_info) == list(step_info)
    for key, value in step_info.items():
        assert type(reset_info[key]) is type(value), key
        if isinstance(value, np.ndarray):
            assert (reset_info[key].dtype, reset_info[key].shape) == (value.dtype, value.shape)
    assert list(channels_in(reset_info)) == list(channels_in(step_info))
    assert set(channels_in(reset_info).values()) == {0.0}
    assert reset_info["fitness"] == 0.0 and reset_info["touched_ball"] is False


def test_unknown_keywords_raise_pythons_own_type_error(drill_id):
    """TorchRL's ``GymEnv`` probes ``frameskip=1`` and retries without it only on
    Python's standard wording."""
    with pytest.raises(TypeError, match=r"__init__\(\) got an unexpected keyword argument "
                                        r"'frameskip'"):
        gym.make(drill_id, frameskip=1)


def test_step_before_the_first_reset_says_so(follow):
    with pytest.raises(RuntimeError, match="before reset"):
        drills.FollowEnv(time_limit=0.3).step(ZERO)


@pytest.mark.parametrize(("kwargs", "error", "match"), [
    ({"time_limit": float("inf")}, ValueError, "time_limit must be a finite number"),
    ({"time_limit": "8"}, TypeError, "time_limit"),
    ({"physics_timestep": 0.0}, ValueError, "physics_timestep"),
    ({"pitch_half_size": (1.0, 1.0)}, ValueError, r"pitch_half_size must be \(half_length"),
    ({"render_width": -1}, ValueError, r"render_width must be an integer in \[1, 8192\]"),
    ({"walker_version": "2021"}, ValueError, "walker_version must be one of"),
    ({"field_margin": float("nan")}, ValueError, "field_margin must be a finite number of metres"),
])
def test_drill_keywords_use_the_shared_validation(kwargs, error, match):
    with pytest.raises(error, match=match):
        drills.DribbleEnv(**kwargs)


def test_importing_football_env_alone_registers_the_drills():
    import subprocess
    import sys

    code = ("import sys, gymnasium, football_env\n"
            "ids = [i for i in football_env.ENV_IDS if i in gymnasium.registry]\n"
            "assert 'drills' not in sys.modules, 'drills imported eagerly'\n"
            "print(len(ids))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.strip() == str(1 + len(drills.DRILLS))
