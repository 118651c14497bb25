"""``stage1 track --backend ray``: one Ray task per snippet, the same experts as one process."""

from __future__ import annotations

import json

import pytest

from baselines.stage1.cli import main

pytestmark = pytest.mark.slow


def test_ray_tasks_train_the_same_experts_as_one_process(mocap_dir, tmp_path):
    ray = pytest.importorskip("ray")
    runs = {}
    for backend in ("local", "ray"):
        work = tmp_path / backend
        args = ["--tiny", "--workdir", str(work), "--mocap", str(mocap_dir)]
        assert main(["convert", *args]) == 0
        assert main(["track", *args, "--backend", backend]) == 0
        runs[backend] = json.loads((work / "experts" / "summary.json").read_text())
    ray.shutdown()
    assert [r["snippet"] for r in runs["ray"]] == [r["snippet"] for r in runs["local"]]
    for ours, theirs in zip(runs["ray"], runs["local"], strict=True):
        assert ours["tracked_fraction"] == theirs["tracked_fraction"]
        assert ours["mean_reward"] == theirs["mean_reward"]
        assert ours["timesteps"] == theirs["timesteps"]
    for name in ("02_01.safetensors", "02_03.safetensors"):
        local = (tmp_path / "local" / "experts" / name).read_bytes()
        assert (tmp_path / "ray" / "experts" / name).read_bytes() == local
