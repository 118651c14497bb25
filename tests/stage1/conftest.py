"""Fixtures of the Stage 1 tests: the mocap folder and one kinematics model."""

from __future__ import annotations

import pytest

from baselines.mocap import HumanoidKinematics
from baselines.mocap.paths import default_mocap_dir
from baselines.stage1.config import Stage1Config
from football_env.scene import Scene


@pytest.fixture(scope="session")
def mocap_dir():
    folder = default_mocap_dir()
    if folder is None or not (folder / "02.asf").exists():
        pytest.skip("CMU mocap clips not found (set HUMANOID_FOOTBALL_MOCAP)")
    return folder


@pytest.fixture(scope="session")
def kin():
    # Stage 1's own body (its config default), not the football scene's default
    return HumanoidKinematics(Scene(1, 0, walker_version=Stage1Config().walker_version))


@pytest.fixture(autouse=True, scope="session")
def _resume_key(tmp_path_factory):
    """Signatures of SB3 resume checkpoints under a key of the test session, not the user's."""
    from baselines.common.signing import KEY_ENV

    mp = pytest.MonkeyPatch()
    mp.setenv(KEY_ENV, str(tmp_path_factory.mktemp("key") / "resume.key"))
    yield
    mp.undo()
