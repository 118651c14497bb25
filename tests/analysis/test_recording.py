"""The recording file format and the recorder."""

import numpy as np
import pytest

from baselines.analysis.recorder import RecordingBuilder
from baselines.analysis.recording import Recording, load_recording, save_recording
from tests.analysis.staging import Stage


def test_round_trip_is_exact_and_atomic(tmp_path) -> None:
    stage = Stage(20, teams={"home": "agent_a", "away": "agent_b"})
    stage.kick(0, 3, (5.0, 1.0), 10)
    qpos = np.random.default_rng(0).normal(size=(20, 37))
    rec = stage.build(qpos=qpos, reward_names=("scoring", "territory"),
                      rewards=np.ones((20, 4, 2), np.float32))
    path = save_recording(rec, tmp_path / "sub" / "m.npz")
    assert sorted(p.name for p in path.parent.iterdir()) == ["m.npz"]  # no temp left behind
    back = load_recording(path)
    assert back.agents == rec.agents and back.team_size == 2
    assert back.reward_names == ("scoring", "territory")
    assert back.team_label(0) == "agent_a" and back.team_label(1) == "agent_b"
    for name in ("ball_pos", "player_pos", "touch", "last_touch", "goal", "pitch", "qpos",
                 "rewards", "fallen", "player_quat"):
        np.testing.assert_array_equal(getattr(back, name), getattr(rec, name))
    assert back.duration == pytest.approx(19 * 0.03)


def test_shape_validation() -> None:
    stage = Stage(5)
    with pytest.raises(ValueError, match="ball_pos"):
        stage.build(ball_pos=np.zeros((4, 3)))


def fake_state(t: int, n: int = 4) -> dict:
    return dict(time=0.03 * t, ball_pos=np.full(3, t, float), ball_vel=np.zeros(3),
                player_pos=np.zeros((n, 3)), player_vel=np.zeros((n, 3)),
                player_quat=np.tile([1.0, 0, 0, 0], (n, 1)), fallen=np.zeros(n, bool),
                touch=np.arange(n) == t % n, last_touch=t % n, goal=0, qpos=np.arange(9.0) + t)


def test_builder_collects_states_and_reward_channels() -> None:
    agents = ["home_0", "home_1", "away_0", "away_1"]
    builder = RecordingBuilder(agents, 2, 0.03, metadata={"teams": {"home": "x"}})
    pitch = dict(length=40.0, width=30.0, goal_width=6.0, goal_height=2.0)
    builder.add(fake_state(0), pitch)
    for t in (1, 2):
        builder.add(fake_state(t), pitch, {a: {"scoring": float(t), "territory": i * 0.1}
                                           for i, a in enumerate(agents)})
    rec = builder.build()
    assert isinstance(rec, Recording) and rec.n_steps == 3
    assert rec.reward_names == ("scoring", "territory")
    np.testing.assert_allclose(rec.rewards[:, 0, 0], [0.0, 1.0, 2.0])
    np.testing.assert_allclose(rec.rewards[2, 3, 1], 0.3, rtol=1e-6)
    np.testing.assert_array_equal(rec.qpos[2], np.arange(9.0) + 2)
    np.testing.assert_array_equal(rec.last_touch, [0, 1, 2])
    assert rec.team_label(0) == "x" and rec.team_label(1) == "away"


def _saved(tmp_path, name="m.npz", **arrays):
    stage = Stage(12)
    for key, value in arrays.items():
        setattr(stage, key, value)
    return save_recording(stage.build(), tmp_path / name)


def test_nan_positions_are_refused_on_load_naming_the_array(tmp_path) -> None:
    """Before: ``analysis report`` failed deep inside with 'cannot convert float NaN'."""
    from baselines.analysis.cli import main

    player_pos = Stage(12).player_pos.copy()
    player_pos[5, 1, 0] = np.nan
    path = _saved(tmp_path, player_pos=player_pos)
    message = rf"{path}: array 'player_pos' has non-finite values .*first at step 5"
    with pytest.raises(ValueError, match=message):
        load_recording(path)
    with pytest.raises(ValueError, match=message):
        main(["report", str(path), "--out", str(tmp_path / "report")])


@pytest.mark.parametrize("name, value, message", [
    ("ball_pos", np.full((12, 3), np.inf), "'ball_pos' has non-finite"),
    ("last_touch", np.full(12, 7), r"'last_touch' has values outside \[-1, 3\]"),
    ("goal", np.full(12, 2), r"'goal' has values outside \[-1, 1\]"),
    ("time", np.arange(12)[::-1] * 0.03, "'time' must not decrease"),
    ("fallen", np.full((12, 4), 3), "'fallen' must be boolean"),
])
def test_bad_arrays_are_named(tmp_path, name, value, message) -> None:
    path = _saved(tmp_path, **{name: value})
    with pytest.raises(ValueError, match=message):
        load_recording(path)


def test_corrupt_recording_names_the_file(tmp_path) -> None:
    path = _saved(tmp_path)
    bad = tmp_path / "cut.npz"
    bad.write_bytes(path.read_bytes()[:200])
    with pytest.raises(ValueError, match="cut.npz: not a readable recording"):
        load_recording(bad)
