"""One instance per drill, shared by the tests (building a scene takes about a second)."""

from __future__ import annotations

import pytest

import drills


@pytest.fixture(scope="session")
def follow():
    return drills.FollowEnv()


@pytest.fixture(scope="session")
def dribble():
    return drills.DribbleEnv()


@pytest.fixture(scope="session")
def shoot():
    return drills.ShootEnv()


@pytest.fixture(scope="session")
def kick():
    return drills.KickToTargetEnv()


@pytest.fixture(params=sorted(drills.DRILLS))
def drill_id(request) -> str:
    return request.param
