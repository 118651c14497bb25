"""A real recorded match (random players) through recording, replay and the whole report."""

import numpy as np
import pytest

football_env = pytest.importorskip("football_env")
if not hasattr(football_env, "parallel_env"):
    pytest.skip("football_env.parallel_env not available yet", allow_module_level=True)

from baselines.analysis import events  # noqa: E402
from baselines.analysis import statistics as st  # noqa: E402
from baselines.analysis.cli import main  # noqa: E402
from baselines.analysis.recorder import RecordingWrapper, play_episode  # noqa: E402
from baselines.analysis.recording import load_recording  # noqa: E402
from baselines.analysis.registry import STATISTICS  # noqa: E402
from baselines.analysis.report import write_report  # noqa: E402
from baselines.analysis.video import replay_frames, write_frames  # noqa: E402
from football_env.rewards import CHANNELS  # noqa: E402


@pytest.fixture(scope="module")
def match_file(tmp_path_factory) -> str:
    out = tmp_path_factory.mktemp("rec") / "match.npz"
    main(["record", "--out", str(out), "--time-limit", "3", "--seed", "7", "--walker",
          "humanoid"])
    return str(out)


def test_recorded_match_is_consistent_with_the_env(match_file) -> None:
    rec = load_recording(match_file)
    assert rec.agents == ("home_0", "home_1", "away_0", "away_1")
    assert rec.n_steps == int(round(3 / 0.03)) + 1
    assert rec.control_timestep == pytest.approx(0.03)
    np.testing.assert_allclose(np.diff(rec.time), 0.03)

    assert set(rec.reward_names) == set(CHANNELS)  # match_result included
    assert rec.rewards.shape == (rec.n_steps, 4, len(CHANNELS))
    assert rec.qpos is not None and np.isfinite(rec.qpos).all()
    np.testing.assert_allclose(np.linalg.norm(rec.player_quat, axis=-1), 1.0, atol=1e-5)
    assert np.all(rec.pitch == rec.pitch[0]) and rec.pitch[0, 0] > rec.pitch[0, 1] > 0
    assert rec.team_label(0) == "home" and rec.metadata["seed"] == 7


def test_territory_agrees_with_the_env_reward_channel(match_file) -> None:
    # the env's territory channel is the team's share on a coarser 16 x 16 grid
    rec = load_recording(match_file)
    channel = rec.rewards[1:, :, rec.reward_names.index("territory")]
    ours = st.territory(rec)
    assert ours.sum() == pytest.approx(1.0)
    assert ours[0] == pytest.approx(channel[:, 0].mean(), abs=0.05)
    assert ours[1] == pytest.approx(channel[:, 2].mean(), abs=0.05)


@pytest.fixture(scope="module")
def chase_file(tmp_path_factory) -> str:
    out = tmp_path_factory.mktemp("chase") / "chase.npz"
    main(["record", "--out", str(out), "--time-limit", "10", "--seed", "3", "--walker",
          "boxhead", "--home", "chaser", "--away", "chaser"])
    return str(out)


def test_ball_chasers_crowd_the_ball(chase_file) -> None:
    # scripted chasers behave like the paper's early-training agents: everyone at the ball
    rec = load_recording(chase_file)
    assert len(events.touches(rec)) > 0 and rec.touch.any()
    # (the team kicking off near the ball gets there first in this short match). Random
    # players on this seed: 0 close to the ball, 0 crowding, no division of labour (nan).
    # Since the bots back off for 1.2 s when stuck beside a still ball (football_env/bots.py)
    # the closer team's share is ~0.29 (0.3+ before) and the teams' division of labour
    # ~0.52 (below 0.5 before): they take turns rather than all pushing at once.
    assert st.close_to_ball(rec).max() > 0.25
    assert st.ball_crowding(rec).max() > 0.1
    labour = st.division_of_labour(rec)
    assert np.all(np.isfinite(labour)) and np.all((labour >= 0) & (labour <= 1))
    assert np.all(st.upright(rec) == 1.0)  # a BoxHead never falls


def test_whole_report_runs_on_a_real_match(match_file, chase_file, tmp_path) -> None:
    md = write_report([match_file, chase_file], tmp_path / "report", nx=24)
    text = md.read_text()
    for stat in STATISTICS:
        assert stat.title in text
    for name in ("trajectories.png", "obso_fields.png", "distributions.png", "statistics.json"):
        assert (tmp_path / "report" / name).stat().st_size > 0
    # the ECDFs need passes of 15 m or more: drawn when there are some, else said so
    drawn = (tmp_path / "report" / "obso_ecdf.png").exists()
    assert drawn != ("Not drawn: no team made a pass of 15 m" in text)
    assert "| Basic | Upright | proportion |" in text


def test_replay_renders_the_recorded_frames(tmp_path, offscreen) -> None:
    env = football_env.parallel_env(time_limit=0.03, render_mode="rgb_array", render_width=48,
                                    render_height=32)
    wrapper = RecordingWrapper(env, tmp_path)
    try:
        wrapper.reset(seed=5)
        live = [env.render()]
        play_episode_steps = 0
        while wrapper.agents:
            wrapper.step({a: env.action_space(a).sample() for a in wrapper.agents})
            live.append(env.render())
            play_episode_steps += 1
        rec = load_recording(wrapper.paths[-1])
        replay = list(replay_frames(rec, env, scoreboard=False))
    finally:
        wrapper.close()
    assert play_episode_steps == 1 and len(replay) == len(live) == rec.n_steps
    for a, b in zip(live, replay, strict=True):
        assert a.shape == b.shape == (32, 48, 3)
        assert np.abs(a.astype(int) - b.astype(int)).max() <= 2  # rasterisation rounding
    video = write_frames(replay, tmp_path / "replay.mp4", fps=1 / rec.control_timestep)
    import imageio.v2 as imageio

    assert len(imageio.mimread(video)) == len(replay)


def test_play_episode_writes_one_file(tmp_path) -> None:
    env = RecordingWrapper(football_env.parallel_env(time_limit=0.3), tmp_path, prefix="ep")
    try:
        path = play_episode(env, seed=1)
    finally:
        env.close()
    assert path is not None and path.name == "ep_0000.npz"
    assert load_recording(path).n_steps == 11


def test_video_command_rebuilds_the_recorded_walker(tmp_path, offscreen) -> None:
    rec_path, video = tmp_path / "box.npz", tmp_path / "box.mp4"
    main(["record", "--out", str(rec_path), "--time-limit", "0.03", "--walker", "boxhead",
          "--home", "chaser", "--away", "chaser"])
    assert load_recording(rec_path).metadata["env"]["walker"] == "boxhead"
    main(["video", str(rec_path), "--out", str(video), "--width", "32", "--height", "24"])
    import imageio.v2 as imageio

    frames = imageio.mimread(video)
    assert len(frames) == 2 and frames[0].shape == (24, 32, 3)
