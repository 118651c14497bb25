"""The SB3 example's smoke mode trains, checkpoints and evaluates (CI smoke test)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]


def test_train_drill_sb3_smoke(tmp_path):
    out = subprocess.run(
        [sys.executable, str(REPO / "examples" / "train_drill_sb3.py"), "--smoke",
         "--env", "HumanoidFollow-v0", "--n-envs", "2", "--out", str(tmp_path)],
        capture_output=True, text=True, timeout=300, cwd=REPO,
    )
    assert out.returncode == 0, out.stderr[-2000:]
    assert (tmp_path / "model.zip").stat().st_size > 0
    assert not list(tmp_path.glob("*.tmp"))  # checkpoints are renamed into place
    assert "trained ppo on HumanoidFollow-v0: 2048 steps" in out.stdout
    assert "eval trained  over 1 episode(s): return" in out.stdout
    assert "eval random   over 1 episode(s): return" in out.stdout and "fitness" in out.stdout


def _example():
    import importlib.util

    spec = importlib.util.spec_from_file_location("train_drill_sb3",
                                                  REPO / "examples" / "train_drill_sb3.py")
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    return example


def test_prior_view_training_envs_see_what_a_prior_sees():
    import drills

    example = _example()
    venv = example.make_training_envs("HumanoidDribble-v0", 2, 0, {}, True, time_limit=1.0)
    single = drills.PriorObservation(example.make_env("HumanoidDribble-v0", {}, False)())
    assert list(venv.observation_space.spaces) == list(single.observation_space.spaces)
    assert set(venv.reset()) == set(single.observation_space.spaces)
    venv.close()


def test_equal_smoke_returns_on_dribble_come_from_an_untouched_ball():
    """Why ``--smoke --env HumanoidDribble-v0`` printed 62.617 for trained and random: the
    reward (ball close to target) depends on the ball alone, which no policy reaches in 3 s;
    the evaluation now reports touches and channel sums, which do tell the policies apart."""
    import numpy as np

    example = _example()
    env_fn = example.make_env("HumanoidDribble-v0", {}, False, time_limit=3.0)
    space = env_fn().action_space

    class Still:
        def predict(self, obs, deterministic=True):
            return np.zeros(space.shape, np.float32), None

    still = example.evaluate(Still(), env_fn, 1, seed=10_000)
    random = example.evaluate(example.RandomAgent(space, 0), env_fn, 1, seed=10_000)
    assert still["return"] == random["return"] and still["touched"] == random["touched"] == 0
    assert still["channels"]["velocity_player_to_ball"] != \
        random["channels"]["velocity_player_to_ball"]
