"""Matches in worker processes (``num_processes``): the same trajectories as threads, errors
and dead workers reported, shared memory released on close."""

from multiprocessing.shared_memory import SharedMemory

import gymnasium as gym
import numpy as np
import pytest

import football_env  # noqa: F401  (registers the ids)
from football_env.vector import FootballSelfPlayVectorEnv

KW = dict(walker="boxhead", team_size=1, time_limit=0.6)


def _assert_same(a, b, where):
    if isinstance(a, dict):
        assert a.keys() == b.keys(), where
        for k in a:
            _assert_same(a[k], b[k], f"{where}/{k}")
    elif isinstance(a, tuple):
        assert len(a) == len(b), where
        for i, (x, y) in enumerate(zip(a, b)):
            _assert_same(x, y, f"{where}[{i}]")
    else:
        assert np.array_equal(np.asarray(a), np.asarray(b)), where


def test_processes_reproduce_threads_through_episode_ends_and_masked_resets():
    threads = FootballSelfPlayVectorEnv(3, **KW)
    processes = FootballSelfPlayVectorEnv(3, num_processes=2, **KW)
    try:
        _assert_same(threads.reset(seed=4), processes.reset(seed=4), "reset")
        rng = np.random.default_rng(0)
        for t in range(45):  # 20-step episodes: two autoresets
            actions = rng.uniform(-1, 1, (3, 2, 3))
            _assert_same(threads.step(actions), processes.step(actions), f"step {t}")
        options = {"reset_mask": np.array([False, True, True]),
                   "ball_pos": np.array([1.0, 2.0])}
        _assert_same(threads.reset(seed=9, options=options),
                     processes.reset(seed=9, options=options), "masked reset")
    finally:
        threads.close()
        processes.close()


def test_make_vec_passes_num_processes_and_matches_the_threaded_env():
    envs = gym.make_vec("HumanoidFootball-v0", num_envs=2, vectorization_mode="vector_entry_point",
                        num_processes=2, **KW)
    reference = gym.make_vec("HumanoidFootball-v0", num_envs=2,
                             vectorization_mode="vector_entry_point", **KW)
    try:
        _assert_same(envs.reset(seed=1), reference.reset(seed=1), "reset")
        for t in range(5):
            actions = envs.action_space.sample()
            _assert_same(envs.step(actions), reference.step(actions), f"step {t}")
    finally:
        envs.close()
        reference.close()


def test_a_dead_worker_is_reported_and_close_releases_the_shared_memory():
    envs = FootballSelfPlayVectorEnv(2, num_processes=2, **KW)
    envs.reset(seed=0)
    name = envs.batch._shm.name
    envs.batch._workers[1].kill()
    envs.batch._workers[1].join()
    with pytest.raises(RuntimeError, match="worker 1 died"):
        envs.step(np.zeros((2, 2, 3)))
    envs.close()
    with pytest.raises(FileNotFoundError):
        SharedMemory(name=name)


def test_bad_settings_fail_before_any_worker_starts():
    with pytest.raises(ValueError, match="num_processes"):
        FootballSelfPlayVectorEnv(2, num_processes=0, **KW)
    with pytest.raises(ValueError, match="walker"):
        FootballSelfPlayVectorEnv(2, num_processes=2, walker="robot")
