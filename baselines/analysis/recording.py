"""The recorded-match file format: a pure-numpy :class:`Recording` and its npz loader/saver.

A recording holds one episode (match). Row ``t`` of every per-step array is the state after
``t`` control steps (row 0 is the state right after ``reset``); event arrays (``touch``,
``goal``, ``rewards``) in row ``t`` describe what happened *during* step ``t`` (row 0 is empty).
See ``docs/recording.md`` for the full format.
"""

from __future__ import annotations

import json
import os
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from baselines.common.files import atomic_path, check_npz

FORMAT_VERSION = 1
#: Largest recording ``load_recording`` reads: the arrays its npz declares, in bytes, checked
#: before any is decompressed (a 90 s 11 v 11 match with ``qpos`` is about 40 MB).
MAX_RECORDING_BYTES = 1 << 30
PITCH_FIELDS = ("length", "width", "goal_width", "goal_height")
TEAMS = ("home", "away")

_ARRAY_FIELDS = (
    "time",
    "ball_pos",
    "ball_vel",
    "player_pos",
    "player_vel",
    "player_quat",
    "fallen",
    "touch",
    "last_touch",
    "goal",
    "pitch",
    "rewards",
)


@dataclass(frozen=True, eq=False)
class Recording:
    """One recorded episode. Player axis ``i`` follows ``agents`` (home players, then away).

    Coordinates: pitch centre at the origin, x along the pitch, home defends x = -length/2
    and attacks +x, z up; metres, seconds.
    """

    agents: tuple[str, ...]
    team_size: int
    control_timestep: float
    time: np.ndarray  # (T,) seconds since reset
    ball_pos: np.ndarray  # (T, 3)
    ball_vel: np.ndarray  # (T, 3)
    player_pos: np.ndarray  # (T, n, 3) root (pelvis) world position
    player_vel: np.ndarray  # (T, n, 3)
    player_quat: np.ndarray  # (T, n, 4) root orientation, wxyz
    fallen: np.ndarray  # (T, n) bool, paper's fallen rule already applied by the env
    touch: np.ndarray  # (T, n) bool, touched the ball during step t
    last_touch: np.ndarray  # (T,) int, index of the last toucher since kickoff, -1 if none
    goal: np.ndarray  # (T,) int, +1 home scored during step t, -1 away scored, 0 none
    pitch: np.ndarray  # (T, 4) length, width, goal_width, goal_height (full extents)
    reward_names: tuple[str, ...] = ()
    rewards: np.ndarray | None = None  # (T, n, K) reward channels per agent
    qpos: np.ndarray | None = None  # (T, nq) physics configuration, for replay
    metadata: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        t, n = self.n_steps, self.n_players
        expected = {
            "ball_pos": (t, 3),
            "ball_vel": (t, 3),
            "player_pos": (t, n, 3),
            "player_vel": (t, n, 3),
            "player_quat": (t, n, 4),
            "fallen": (t, n),
            "touch": (t, n),
            "last_touch": (t,),
            "goal": (t,),
            "pitch": (t, 4),
        }
        for name, shape in expected.items():
            got = np.shape(getattr(self, name))
            if got != shape:
                raise ValueError(f"Recording.{name} has shape {got}, expected {shape}")
        if n != 2 * self.team_size:
            raise ValueError(f"{n} agents do not make two teams of {self.team_size}")
        if self.rewards is not None and np.shape(self.rewards) != (t, n, len(self.reward_names)):
            raise ValueError("Recording.rewards must have shape (T, n, len(reward_names))")
        if self.qpos is not None and len(self.qpos) != t:
            raise ValueError("Recording.qpos must have one row per step")

    def check_values(self, where: str = "recording") -> None:
        """Raises ``ValueError`` naming the array whose values cannot describe a match.

        Float arrays must be finite, ``fallen`` / ``touch`` boolean, ``last_touch`` in
        [-1, n), ``goal`` in {-1, 0, 1}, ``time`` non-decreasing, pitch sizes positive.
        """
        def bad(name: str, problem: str, mask: np.ndarray) -> ValueError:
            rows = np.flatnonzero(np.asarray(mask).reshape(len(mask), -1).any(axis=1))
            return ValueError(f"{where}: array {name!r} {problem} ({int(np.sum(mask))} "
                              f"value(s), first at step {int(rows[0])})")

        if not (np.isfinite(self.control_timestep) and self.control_timestep > 0):
            raise ValueError(f"{where}: control_timestep must be positive and finite, "
                             f"got {self.control_timestep}")
        floats = ["time", "ball_pos", "ball_vel", "player_pos", "player_vel", "player_quat",
                  "pitch", "rewards", "qpos"]
        for name in floats:
            value = getattr(self, name)
            if value is None:
                continue
            value = np.asarray(value)
            if not np.issubdtype(value.dtype, np.number) or np.iscomplexobj(value):
                raise ValueError(f"{where}: array {name!r} has dtype {value.dtype}, expected "
                                 "real numbers")
            if not np.isfinite(value).all():
                raise bad(name, "has non-finite values (NaN or inf)", ~np.isfinite(value))
        for name in ("fallen", "touch"):
            value = np.asarray(getattr(self, name))
            if value.dtype != bool and not np.isin(value, (0, 1)).all():
                raise bad(name, "must be boolean", ~np.isin(value, (0, 1)))
        for name, low, high in (("last_touch", -1, self.n_players - 1), ("goal", -1, 1)):
            value = np.asarray(getattr(self, name))
            if not np.issubdtype(value.dtype, np.integer):
                raise ValueError(f"{where}: array {name!r} has dtype {value.dtype}, expected "
                                 "integers")
            if ((value < low) | (value > high)).any():
                raise bad(name, f"has values outside [{low}, {high}]",
                          (value < low) | (value > high))
        if (np.diff(self.time) < 0).any():
            raise bad("time", "must not decrease", np.r_[False, np.diff(self.time) < 0])
        if (self.pitch <= 0).any():
            raise bad("pitch", "sizes must be positive", self.pitch <= 0)

    @property
    def n_steps(self) -> int:
        """Number of recorded states (control steps + 1)."""
        return len(self.time)

    @property
    def n_players(self) -> int:
        return len(self.agents)

    @property
    def duration(self) -> float:
        """Played time in seconds (number of control steps times the control timestep)."""
        return (self.n_steps - 1) * self.control_timestep

    @property
    def team(self) -> np.ndarray:
        """(n,) team index per player: 0 home, 1 away."""
        return np.repeat(np.arange(2), self.team_size)

    def players(self, team: int) -> np.ndarray:
        """Player indices of ``team`` (0 home, 1 away)."""
        return np.flatnonzero(self.team == team)

    def team_label(self, team: int) -> str:
        """Who played ``team``: ``metadata['teams'][side]`` if given, else the side's name."""
        labels = self.metadata.get("teams", {})
        return str(labels.get(TEAMS[team], TEAMS[team]))

    def attack_sign(self, team: int) -> float:
        """+1 if ``team`` attacks +x (home), -1 otherwise."""
        return 1.0 if team == 0 else -1.0

    def pitch_dict(self, step: int = 0) -> dict[str, float]:
        return dict(zip(PITCH_FIELDS, map(float, self.pitch[step]), strict=True))


def save_recording(rec: Recording, path: str | os.PathLike[str]) -> Path:
    """Write ``rec`` to ``path`` as compressed npz, atomically (``baselines.common.files``)."""
    path = Path(path)
    arrays: dict[str, np.ndarray] = {name: np.asarray(getattr(rec, name)) for name in _ARRAY_FIELDS
                                     if getattr(rec, name) is not None}
    if rec.qpos is not None:
        arrays["qpos"] = np.asarray(rec.qpos)
    header = {
        "format_version": FORMAT_VERSION,
        "agents": list(rec.agents),
        "team_size": rec.team_size,
        "control_timestep": rec.control_timestep,
        "reward_names": list(rec.reward_names),
        "pitch_fields": list(PITCH_FIELDS),
        "metadata": rec.metadata,
    }
    arrays["header"] = np.array(json.dumps(header))
    with atomic_path(path) as tmp, open(tmp, "wb") as f:
        np.savez_compressed(f, **arrays)
    return path


def load_recording(path: str | os.PathLike[str]) -> Recording:
    """Load and validate a recording written by :func:`save_recording` (no simulator needed).

    Errors name the file and the bad array (``Recording.check_values``); a file whose
    arrays would take more than ``MAX_RECORDING_BYTES`` is refused before decompression.
    """
    check_npz(path, MAX_RECORDING_BYTES, "recording")
    try:
        with np.load(path, allow_pickle=False) as data:
            header = json.loads(str(data["header"]))
            if header["format_version"] > FORMAT_VERSION:
                raise ValueError(f"{path}: format version {header['format_version']} is newer "
                                 f"than this loader ({FORMAT_VERSION})")
            arrays = {name: data[name] for name in _ARRAY_FIELDS if name in data}
            qpos = data["qpos"] if "qpos" in data else None
        missing = [n for n in _ARRAY_FIELDS if n not in arrays and n != "rewards"]
        if missing:
            raise ValueError(f"{path}: not a recording, arrays {missing} are missing")
        rec = Recording(
            agents=tuple(header["agents"]),
            team_size=int(header["team_size"]),
            control_timestep=float(header["control_timestep"]),
            reward_names=tuple(header["reward_names"]),
            qpos=qpos,
            metadata=header.get("metadata", {}),
            **arrays,
        )
    except (OSError, EOFError, KeyError, TypeError, json.JSONDecodeError, zipfile.BadZipFile,
            ValueError, RecursionError) as error:
        if str(path) in str(error):
            raise
        raise ValueError(f"{path}: not a readable recording ({type(error).__name__}: "
                         f"{error})") from error
    rec.check_values(str(path))
    return rec
