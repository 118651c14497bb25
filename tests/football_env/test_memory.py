"""Memory: MuJoCo's arena sized for the team size (11 v 11 neither warns nor takes
gigabytes), and envs freed when dropped (the suite's processes stay small)."""

from __future__ import annotations

import gc
import subprocess
import sys
import weakref

import mujoco
import numpy as np
import pytest

import football_env


def _warnings(data) -> dict[str, int]:
    return {mujoco.mjtWarning(i).name: data.warning[i].number
            for i in range(len(data.warning)) if data.warning[i].number}


def test_a_dropped_env_is_freed():
    """``functools.cache`` on ``observation_space`` used to keep every env alive."""
    env = football_env.parallel_env(team_size=1, time_limit=0.3)
    env.observation_space("home_0"), env.action_space("away_0")
    env.reset(seed=0)
    ref = weakref.ref(env)
    del env
    gc.collect()
    assert ref() is None


_ELEVEN_A_SIDE = """
import mujoco
import football_env
from football_env.scene import arena_bytes

env = football_env.parallel_env(team_size=11, time_limit=0.3)
model, data = env.game.scene.model, env.game.scene.data
assert model.narena == arena_bytes(22) < 100 * 2**20, model.narena  # dm_control's: 5.4 GB
obs, _ = env.reset(seed=0)
assert obs["home_0"]["opponents"].shape == (11, 27)
assert obs["home_0"]["teammates"].shape == (10, 27)
env.step({a: env.action_space(a).sample() for a in env.agents})
warnings = {mujoco.mjtWarning(i).name: data.warning[i].number
            for i in range(len(data.warning)) if data.warning[i].number}
assert warnings == {}, warnings
"""


def test_eleven_a_side_builds_and_plays_without_arena_warnings():
    """In its own interpreter: an 11 v 11 env is about 1.1 GB of model (textures), which
    would otherwise stay in the test process's peak memory (README: under 2 GB)."""
    result = subprocess.run([sys.executable, "-c", _ELEVEN_A_SIDE], capture_output=True,
                            text=True, timeout=600)
    assert result.returncode == 0, result.stderr[-2000:]


@pytest.mark.slow
def test_an_eleven_a_side_scrum_fits_the_arena():
    """All 22 players packed around the ball (rings 0.45 to 1.8 m), random actions: the
    measured worst case is about 15 MB of arena and stack (``docs/observations.md``)."""
    env = football_env.parallel_env(team_size=11, pitch_half_size=(40.0, 30.0), time_limit=5.0)
    scene, rng = env.game.scene, np.random.default_rng(0)
    env.reset(seed=0)
    k = 0
    for radius, count in ((0.45, 6), (0.9, 12), (1.35, 18)):
        for j in range(count):
            if k < scene.num_players:
                angle = 2 * np.pi * j / count
                scene.place_walker(k, radius * np.cos(angle), radius * np.sin(angle),
                                   rng.uniform(-np.pi, np.pi))
                k += 1
    scene.place_ball((0.0, 0.0, 0.0))
    mujoco.mj_forward(scene.model, scene.data)
    for _ in range(100):
        env.step({a: rng.uniform(-1, 1, 56) for a in env.agents})
    assert _warnings(scene.data) == {}
    assert scene.data.maxuse_arena + scene.data.maxuse_stack < scene.model.narena / 2
