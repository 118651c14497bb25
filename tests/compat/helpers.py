"""Shared pieces of the library-compatibility tests: scripted kick-offs and info checks."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from football_env import constants

#: Arena half extents (m) of the scripted matches: small, so the goal is a short roll away.
PITCH = (10.0, 7.5)
#: Fast settings for the one-versus-one BoxHead matches the integration tests run.
BOXHEAD_1V1 = {"walker": "boxhead", "team_size": 1, "pitch_half_size": PITCH}


@dataclass(frozen=True)
class ScriptedKickOff:
    """A ``FootballGame`` spawner: players lined up at rest in their own half, far from the
    ball, and the ball either at the centre spot at rest (``ball_speed=0``: no goal for
    seconds) or ``ball_speed`` m/s towards the away goal from 2 m before its mouth (home
    scores within a few control steps, again after every kick-off). Picklable, so envs built
    with it work in subprocess workers."""

    ball_speed: float = 0.0

    def __call__(self, game: Any, rng: np.random.Generator) -> None:
        scene = game.scene
        half_length = scene.pitch.half_length
        n = scene.num_players
        for i in range(n):
            scene.place_walker(i, -0.6 * half_length, 3.0 * (i - (n - 1) / 2), 0.0)
        if self.ball_speed:
            scene.place_ball((half_length - 2.0, 0.0, constants.INIT_BALL_Z),
                             (self.ball_speed, 0.0, 0.0))
        else:
            scene.place_ball((0.0, 0.0, constants.INIT_BALL_Z))


SCORING = ScriptedKickOff(ball_speed=8.0)
QUIET = ScriptedKickOff()


def object_leaves(infos: Mapping[str, Any], prefix: str = "") -> list[str]:
    """Keys (``a/b`` for nested dicts) whose value is not a numeric or bool NumPy array."""
    bad = []
    for key, value in infos.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping):
            bad += object_leaves(value, f"{name}/")
        elif not (isinstance(value, np.ndarray) and value.dtype != object):
            bad.append(f"{name}: {type(value).__name__} {getattr(value, 'dtype', '')} "
                       f"{value!r:.80}")
    return bad
