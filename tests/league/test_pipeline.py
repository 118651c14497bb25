"""``python -m baselines.pipeline``: Stage 1 -> 2 -> 3 end to end (tiny), and its hooks."""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
from pathlib import Path

import pytest

from baselines.pipeline import build_parser, prior_paths, run_stage2

REPO = Path(__file__).resolve().parents[2]


def _has_stage2() -> bool:
    try:
        return importlib.util.find_spec("baselines.stage2.cli") is not None
    except ModuleNotFoundError:
        return False


def test_stage2_hook_fails_fast_naming_what_is_missing(tmp_path):
    if _has_stage2():
        pytest.skip("baselines.stage2 is present")
    with pytest.raises(SystemExit, match="stage 2 is not available"):
        run_stage2(tmp_path, tmp_path / "decoder.safetensors", tiny=True, preset="paper")


def test_pipeline_cli_names_the_stages():
    args = build_parser().parse_args(["all", "--tiny", "--workdir", "x"])
    assert args.command == "all" and args.tiny and args.backend == "local"
    assert [p.name for p in prior_paths(Path("d"))] == [
        "follow.safetensors", "dribble.safetensors", "kick_to_target.safetensors",
        "shoot.safetensors"]


@pytest.mark.slow
def test_tiny_pipeline_runs_end_to_end(tmp_path):
    mocap = os.environ.get("HUMANOID_FOOTBALL_MOCAP")
    if not mocap:
        pytest.skip("HUMANOID_FOOTBALL_MOCAP is not set (Stage 1 needs mocap clips)")
    if not _has_stage2():
        pytest.skip("baselines.stage2 (helper 'policy') is not merged yet")
    env = dict(os.environ, PYTHONPATH=str(REPO), HUMANOID_FOOTBALL_PROGRESS="0")
    subprocess.run([sys.executable, "-m", "baselines.pipeline", "all", "--tiny", "--workdir",
                    str(tmp_path)], check=True, env=env, cwd=REPO, timeout=1800)
    for p in prior_paths(tmp_path):
        assert p.exists()
    for name in ("elo.csv", "fitness.csv", "payoff.csv", "elo.png", "payoff.png"):
        assert (tmp_path / "stage3" / name).exists()
    import json  # the paper's setup, shrunk: Stage 1's decoder, Stage 2's four priors

    config = json.loads((tmp_path / "stage3" / "config.json").read_text())
    assert config["preset"] == "paper+tiny" and config["walker"] == "humanoid"
    assert config["decoder"] == str(tmp_path / "stage1" / "npmp" / "decoder.safetensors")
    assert len(config["priors"]) == 4 and config["mpo"]["use_lstm"]
    agent = json.loads((tmp_path / "stage3" / "policies" / "agent_0.json").read_text())
    assert agent["action_space"] == "npmp_latent" and agent["decoder"]["name"] == "decoder"
