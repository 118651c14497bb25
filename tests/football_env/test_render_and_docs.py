"""Real frames headless, the match command, and documentation of every key."""

from pathlib import Path

import numpy as np
import pytest

import football_env
from football_env.__main__ import main

DOCS = Path(__file__).resolve().parents[2] / "docs" / "observations.md"


def test_rgb_array_frames_are_real_and_follow_the_state(offscreen):
    env = football_env.parallel_env(render_mode="rgb_array", render_width=320, render_height=180)
    try:
        env.reset(seed=0)
        first = env.render()
        assert first.shape == (180, 320, 3) and first.dtype == np.uint8
        assert first.std() > 10  # not a blank image
        state = env.match_state()
        for _ in range(15):
            env.step({a: np.ones(56) for a in env.agents})
        moved = env.render()

        def changed(frame):  # share of pixels that differ from the first frame
            return float((np.abs(frame.astype(int) - first.astype(int)) > 8).any(axis=2).mean())

        assert changed(moved) > 0.002
        replayed = env.render_qpos(state["qpos"], env.pitch())
        assert changed(replayed) < 0.001
    finally:
        env.close()


def test_every_observation_and_match_state_key_is_documented():
    if not DOCS.exists():  # run from an installed wheel (.ci/wheel_check.sh): no docs folder
        pytest.skip(f"{DOCS} not found (tests run outside the repository)")
    text = DOCS.read_text()
    env = football_env.parallel_env()
    env.reset(seed=0)
    for key in env.observation_space("home_0"):
        assert f"`{key}`" in text, key
    for key in env.match_state():
        assert f"`{key}`" in text, key


def test_match_command_plays_and_reports(tmp_path, capsys, offscreen):
    video = tmp_path / "match.mp4"
    summary = main(["--time-limit", "0.6", "--video", str(video), "--width", "96",
                    "--height", "64", "--video-every", "4"])
    assert summary["steps"] == 20
    assert video.stat().st_size > 1000
    out = capsys.readouterr().out
    assert "final score" in out
    assert "home [chaser_shooter,defender] vs away [chaser_shooter,defender]" in out
    assert "rendering  osmesa" in out or "rendering  egl" in out  # which backend renders


def test_match_command_says_random_humanoids_collapse(capsys):
    main(["--walker", "humanoid", "--time-limit", "0.3", "--video", ""])
    assert "humanoids acting at random collapse" in capsys.readouterr().out
    for bad, reason in ((["--walker", "humanoid", "--home", "chaser"], "BoxHead bot"),
                        (["--home", "foo"], "unknown policy 'foo'"),
                        (["--team-size", "0"], "team_size must be an integer in [1, 11]")):
        with pytest.raises(SystemExit) as exit_:  # a usage error: one line, no traceback
            main([*bad, "--time-limit", "0.3", "--video", ""])
        assert exit_.value.code == 2
        lines = capsys.readouterr().err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("python -m football_env: error: ")
        assert reason in lines[0]


def test_scoreboard_overlay_and_whole_pitch_framing():
    from football_env.render import fit_distance, overlay_scoreboard

    frame = np.zeros((180, 320, 3), np.uint8)
    drawn = overlay_scoreboard(frame, (2, 1), 75.0)
    assert drawn[:20, :120].any() and not drawn[60:].any()  # text box top left only
    # a longer pitch needs a more distant camera; a wider frame a closer one
    assert fit_distance(20, 12, 45, 16 / 9) > fit_distance(15, 12, 45, 16 / 9)
    assert fit_distance(20, 12, 45, 16 / 9) < fit_distance(20, 12, 45, 4 / 3)


@pytest.mark.slow
def test_human_mode_opens_and_closes_the_viewer_under_a_virtual_display():
    """Needs ``xvfb-run`` (Debian ``xvfb``) and GLFW; runs in a fresh interpreter because
    the GL backend is fixed when mujoco is first imported."""
    import os
    import shutil
    import subprocess
    import sys

    if shutil.which("xvfb-run") is None:
        pytest.skip("xvfb-run not installed")
    script = (
        "import numpy as np, football_env\n"
        "env = football_env.parallel_env(render_mode='human', time_limit=0.3)\n"
        "env.reset(seed=0)\n"
        "[env.step({a: np.zeros(56) for a in env.agents}) for _ in range(5)]\n"
        "print('viewer', env._renderer._viewer.is_running())\n"
        "env.close()\n"
    )
    env = dict(os.environ, MUJOCO_GL="glfw", PYOPENGL_PLATFORM="")
    out = subprocess.run(["xvfb-run", "-a", sys.executable, "-c", script], env=env,
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr[-2000:]
    assert "viewer True" in out.stdout


def test_software_rasterisers_are_detected_and_get_the_small_default_frame(offscreen):
    from football_env.render import SOFTWARE_SIZE, is_software

    assert is_software("egl", "llvmpipe (LLVM 15.0.6, 256 bits)")  # Mesa on the CPU via EGL
    assert is_software("glfw", "softpipe") and is_software("osmesa", "")
    assert not is_software("egl", "NVIDIA H100 80GB HBM3/PCIe/SSE2")
    env = football_env.parallel_env(walker="boxhead", team_size=1, render_mode="rgb_array")
    try:
        env.reset(seed=0)
        frame = env.render()
        renderer = env._renderer
        if renderer.software:  # e.g. OSMesa in CI: no shadows, 640 x 360 by default
            assert frame.shape == (SOFTWARE_SIZE[1], SOFTWARE_SIZE[0], 3)
            assert "software" in renderer.describe()
        else:
            assert frame.shape == (540, 960, 3)
    finally:
        env.close()
