"""Shared test configuration: headless rendering and the mocap data path."""

import os
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "osmesa")
os.environ.setdefault("PYOPENGL_PLATFORM", "osmesa")

REPO = Path(__file__).resolve().parents[1]
DEFAULT_MOCAP = REPO.parent / "shared" / "mocap" / "cmu"
MOCAP_DIR = Path(os.environ.get("HUMANOID_FOOTBALL_MOCAP", DEFAULT_MOCAP))
