"""The report on a constructed match with passes, an interception and a goal."""

import json

import numpy as np
import pytest

from baselines.analysis.cli import main
from baselines.analysis.recording import save_recording
from tests.analysis.staging import Stage


def scripted_match(seed: int):
    """home_0 -> home_1 (18 m), intercepted by away_0, who scores; labels a vs b."""
    rng = np.random.default_rng(seed)
    stage = Stage(301, teams={"home": "agent_a", "away": "agent_b"})
    stage.player_vel[:, :, :2] = rng.normal(0, 1.0, (4, 2))
    stage.ball_pos[:, :2] = [-12.0, -3.0]
    stage.kick(0, 20, (5.0, 4.0), 80)
    stage.player_pos[:, 1, :2] = [4.0, 5.0]
    stage.receive(1, 80)
    stage.kick(1, 90, (8.0, 2.0), 100)
    stage.receive(2, 100)  # interception by away_0
    stage.kick(2, 110, (-19.5, 0.0), 200)  # shot at the home goal (x = -20)
    stage.goal[200] = -1
    stage.ball_pos[200:, :2] = 0.0  # restart
    stage.last_touch[200:] = -1
    return stage.build()


def test_report_on_scripted_matches(tmp_path) -> None:
    paths = [str(save_recording(scripted_match(s), tmp_path / f"m{s}.npz")) for s in range(3)]
    main(["report", *paths, "--out", str(tmp_path / "rep"), "--grid", "24"])
    stats = json.loads((tmp_path / "rep" / "statistics.json").read_text())
    a, b = stats["agent_a"], stats["agent_b"]
    assert a["episodes"] == 3 and a["goals_against"] == 3 and b["goals_for"] == 3
    per90 = 90.0 / (300 * 0.03)
    assert a["passes_10m"]["mean"] == pytest.approx(per90)
    assert a["pass_range"]["mean"] == 1.0
    # one pass >= 5 m out of 3 touches (home_1 receives, then kicks separately)
    assert a["pass_frequency"]["mean"] == pytest.approx(1 / 3)
    assert b["net_interceptions"]["mean"] == pytest.approx(per90)
    assert a["interceptions_by_opponent"]["mean"] == pytest.approx(per90)
    assert a["receiver_obso"]["n"] == 3 and a["receiver_obso"]["mean"] > 0
    assert 0 < a["total_receiver_obso"]["mean"] < 1
    assert b["receiver_obso"]["n"] == 0  # agent_b made no pass
    assert a["speed"]["se"] > 0  # different speeds per episode
    md = (tmp_path / "rep" / "report.md").read_text()
    assert "| agent_a | " in md and "Receiver OBSO" in md


def test_report_on_one_match_without_passes_says_what_it_leaves_out(tmp_path) -> None:
    """One match, no passes: no empty ECDF panels, the OBSO moment says there was no pass,
    undefined statistics are named, and no docstring markup reaches the Markdown."""
    stage = Stage(120, teams={"home": "a", "away": "b"})
    stage.ball_pos[:, :2] = np.linspace([-5.0, 0.0], [5.0, 2.0], 120)
    stage.kick(0, 10, (0.0, 1.0), 60)
    path = save_recording(stage.build(), tmp_path / "one.npz")
    (tmp_path / "rep").mkdir()
    (tmp_path / "rep" / "obso_ecdf.png").write_bytes(b"stale")  # from an earlier report
    main(["report", str(path), "--out", str(tmp_path / "rep"), "--grid", "16"])
    md = (tmp_path / "rep" / "report.md").read_text()
    assert not (tmp_path / "rep" / "obso_ecdf.png").exists()
    assert "Not drawn: no team made a pass of 15 m or more" in md
    assert "there were no passes" in md and "at the longest pass" not in md
    assert "Undefined in every episode, so not drawn:" in md and "Pass range" in md
    assert "``" not in md and ":func:" not in md
