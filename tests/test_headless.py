"""Headless machines: every way of having no OpenGL ends in one line that names the fix, the
commands play on without a video, and every package chooses the backend before mujoco.

MuJoCo fixes its backend when it is first imported, so the commands run in fresh
interpreters with ``MUJOCO_GL`` set for them (``football_env.gl``)."""

from __future__ import annotations

import os
import subprocess
import sys
from ctypes.util import find_library

import pytest

import football_env
from football_env import gl
from football_env.gl import RenderingUnavailable


def run(args: list[str], gl_value: str | None, **kwargs) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "PYOPENGL_PLATFORM")}
    if gl_value is not None:
        env["MUJOCO_GL"] = gl_value
    env["HUMANOID_FOOTBALL_PROGRESS"] = "0"
    return subprocess.run([sys.executable, *args], env=env, capture_output=True, text=True,
                          timeout=300, **kwargs)


@pytest.mark.parametrize("gl_value", ["disable", "osmesa"])
def test_match_is_played_and_reported_without_a_video(gl_value, tmp_path):
    if gl_value == "osmesa" and find_library("OSMesa"):
        pytest.skip("OSMesa is installed here: MUJOCO_GL=osmesa renders")
    video = tmp_path / "match.mp4"
    out = run(["-m", "football_env", "--time-limit", "0.3", "--video", str(video)], gl_value)
    assert out.returncode == 0 and "Traceback" not in out.stderr, out.stderr[-2000:]
    lines = [line for line in out.stdout.splitlines() if line.startswith("no video: ")]
    assert len(lines) == 1, out.stdout
    fix = {"disable": "rendering is disabled (MUJOCO_GL=disable)",
           "osmesa": "libOSMesa is not installed: apt-get install libosmesa6"}[gl_value]
    assert fix in lines[0] and "final score" in out.stdout
    assert not video.exists()


def test_video_command_without_gl_is_one_line(tmp_path):
    recording = tmp_path / "match.npz"
    out = run(["-m", "baselines.analysis", "record", "--out", str(recording), "--time-limit",
               "0.06"], "disable")
    assert out.returncode == 0, out.stderr[-2000:]
    assert "final score  home 0 - 0 away" in out.stdout and str(recording) in out.stdout
    out = run(["-m", "baselines.analysis", "video", str(recording), "--out",
               str(tmp_path / "match.mp4")], "disable")
    assert out.returncode == 1 and "Traceback" not in out.stderr
    assert out.stderr.strip().splitlines() == [
        "no video: rendering is disabled (MUJOCO_GL=disable); unset it, or set MUJOCO_GL=egl "
        "or osmesa, to render"]


def test_every_package_chooses_the_backend_before_mujoco_is_imported():
    """What ``MUJOCO_GL`` holds when mujoco is first imported, importing each package first
    (Stage 1 imported mujoco before the package chose, and missed EGL)."""
    probe = (
        "import importlib, os, sys\n"
        "seen = []\n"
        "class Spy:\n"
        "    def find_spec(self, name, path=None, target=None):\n"
        "        if name == 'mujoco' and not seen:\n"
        "            seen.append(os.environ.get('MUJOCO_GL'))\n"
        "        return None\n"
        "sys.meta_path.insert(0, Spy())\n"
        "importlib.import_module(sys.argv[1])\n"
        "import football_env.gl as gl\n"
        "print(repr(seen[0] if seen else 'not imported'))\n"
    )
    # what the package picks on this machine without a display
    expected = next((name for name, library in gl.OFFSCREEN_LIBRARIES.items()
                     if find_library(library)), None)
    env_without = {k: v for k, v in os.environ.items()
                   if k not in ("MUJOCO_GL", "PYOPENGL_PLATFORM", "DISPLAY", "WAYLAND_DISPLAY")}
    for module in ("baselines.stage1.cli", "baselines.mocap", "drills", "football_env"):
        out = subprocess.run([sys.executable, "-c", probe, module], env=env_without,
                             capture_output=True, text=True, timeout=120)
        assert out.returncode == 0, out.stderr[-2000:]
        assert out.stdout.split()[-1] in (repr(expected), "'not imported'"), (module, out.stdout)


def test_no_gl_reasons_name_the_fix(monkeypatch):
    monkeypatch.setenv("MUJOCO_GL", "disable")
    assert "MUJOCO_GL=disable" in gl.offscreen_problem()
    monkeypatch.setenv("MUJOCO_GL", "osmesa")
    monkeypatch.setattr(gl, "find_library", lambda name: None)
    assert gl.offscreen_problem() == (
        f"MUJOCO_GL=osmesa but libOSMesa is not installed: {gl.INSTALL_HINT}")
    monkeypatch.delenv("MUJOCO_GL")
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    if sys.platform.startswith("linux"):
        assert "no display and no offscreen OpenGL library" in gl.offscreen_problem()
        assert "apt-get install libosmesa6" in gl.INSTALL_HINT


@pytest.mark.parametrize("gl_value", ["disable", "egl", "glfw"])
def test_human_mode_without_a_display_raises_before_glfw(gl_value, monkeypatch):
    """GLFW without a display ends the process from C (Gymnasium's ``check_env`` renders):
    the renderer raises a Python error first."""
    monkeypatch.setenv("MUJOCO_GL", gl_value)
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    if gl_value == "glfw" and not sys.platform.startswith("linux"):
        pytest.skip("GLFW has a display outside Linux")
    env = football_env.parallel_env(walker="boxhead", team_size=1, render_mode="human")
    try:
        env.reset(seed=0)
        with pytest.raises(RenderingUnavailable, match="render_mode='rgb_array' headless"):
            env.render()
    finally:
        env.close()
