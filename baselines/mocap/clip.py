"""Reference clips for the CMU humanoid: the state trajectory, resampling and snippets.

A :class:`Clip` is the walker's generalised coordinates at the control
timestep: ``qpos`` (T, 63) = root position (m, world, z up), root quaternion
(w, x, y, z), 56 hinge angles (rad) in actuator (alphabetical) order;
``qvel`` (T, 62) = root linear velocity (world), root angular velocity (root
frame, MuJoCo free-joint convention), 56 joint velocities. Paper, appendix
"Motion Capture and NPMP Training Details": snippets are resampled to the
30 ms control timestep and cut into 4-8 s pieces.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

import mujoco
import numpy as np

from baselines.common.files import atomic_path, check_npz, plain_name, reading
from baselines.mocap.humanoid import ROOT_QPOS

#: Largest clip file ``load_clips`` reads (bytes of arrays, checked before decompression):
#: the 28 clips of the paper's set take about 10 MB.
MAX_CLIPS_BYTES = 1 << 30
#: Longest clip step ``dt`` accepted (s); the CMU frames are 1/120 s, control steps 0.03 s.
MAX_CLIP_DT = 1.0
#: Most steps of one clip (an hour at 120 Hz).
MAX_CLIP_STEPS = 432_000


@dataclass
class Clip:
    """One reference trajectory at a fixed timestep ``dt`` (s)."""

    name: str
    dt: float
    qpos: np.ndarray
    qvel: np.ndarray
    joint_names: tuple[str, ...]

    def __post_init__(self):
        # the name becomes file names (experts/<name>.safetensors): no folders, no dots first
        plain_name(self.name, "clip name")
        check_clip_dt(self.dt, f"clip {self.name!r}")
        self.qpos = np.asarray(self.qpos, dtype=np.float64)
        self.qvel = np.asarray(self.qvel, dtype=np.float64)
        if len(self.qpos) > MAX_CLIP_STEPS:
            raise ValueError(f"clip {self.name!r}: {len(self.qpos)} steps, more than "
                             f"{MAX_CLIP_STEPS}")
        if self.qpos.ndim != 2 or self.qpos.shape[1] != ROOT_QPOS + len(self.joint_names):
            raise ValueError(f"clip {self.name!r}: qpos shape {self.qpos.shape} does not match "
                             f"{len(self.joint_names)} joints")
        if self.qvel.shape != (len(self.qpos), self.qpos.shape[1] - 1):
            raise ValueError(f"clip {self.name!r}: qvel shape {self.qvel.shape}")
        for key in ("qpos", "qvel"):
            finite = np.isfinite(getattr(self, key)).all(axis=1)
            if not finite.all():
                raise ValueError(f"clip {self.name!r}: {key} has NaN or inf values (first at "
                                 f"step {int(np.argmin(finite))})")

    @property
    def num_steps(self) -> int:
        return len(self.qpos)

    @property
    def duration(self) -> float:
        return (self.num_steps - 1) * self.dt


def check_clip_dt(dt, where: str) -> float:
    """``dt`` (s) if a finite number in (0, ``MAX_CLIP_DT``]; else a ``ValueError``."""
    number = isinstance(dt, (int, float, np.floating, np.integer)) and not isinstance(dt, bool)
    if not (number and np.isfinite(dt) and 0 < dt <= MAX_CLIP_DT):
        raise ValueError(f"{where}: dt must be a number of seconds in (0, {MAX_CLIP_DT}], "
                         f"got {float(dt) if number else dt!r}")
    return float(dt)


def quat_slerp(q0: np.ndarray, q1: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Row-wise spherical interpolation between unit quaternions (N, 4) with weights (N,)."""
    dot = np.sum(q0 * q1, axis=-1)
    q1 = np.where(dot[:, None] < 0, -q1, q1)
    dot = np.abs(dot).clip(-1.0, 1.0)
    theta = np.arccos(dot)
    small = theta < 1e-6
    s = np.where(small, 1.0, np.sin(theta))
    a = np.where(small, 1.0 - w, np.sin((1.0 - w) * theta) / s)
    b = np.where(small, w, np.sin(w * theta) / s)
    out = a[:, None] * q0 + b[:, None] * q1
    return out / np.linalg.norm(out, axis=-1, keepdims=True)


def resample_qpos(qpos: np.ndarray, source_dt: float, target_dt: float) -> np.ndarray:
    """Resamples qpos: linear for positions and angles, slerp for the root quaternion."""
    T = len(qpos)
    duration = (T - 1) * source_dt
    times = np.arange(0.0, duration + 1e-9, target_dt)
    u = times / source_dt
    i0 = np.minimum(np.floor(u).astype(int), T - 1)
    i1 = np.minimum(i0 + 1, T - 1)
    w = u - i0
    out = (1 - w)[:, None] * qpos[i0] + w[:, None] * qpos[i1]
    out[:, 3:7] = quat_slerp(qpos[i0, 3:7], qpos[i1, 3:7], w)
    return out


def finite_difference_qvel(model: mujoco.MjModel, qpos_index: np.ndarray, qvel_index: np.ndarray,
                           qpos: np.ndarray, dt: float) -> np.ndarray:
    """Central-difference velocities of a walker trajectory (``mj_differentiatePos``)."""
    full = np.tile(model.qpos0, (len(qpos), 1))
    full[:, qpos_index] = qpos
    vel = np.empty((len(qpos), model.nv))
    for t in range(len(qpos)):
        a, b = max(t - 1, 0), min(t + 1, len(qpos) - 1)
        mujoco.mj_differentiatePos(model, vel[t], (b - a) * dt, full[a], full[b])
    return vel[:, qvel_index]


def cut_snippets(clip: Clip, min_seconds: float = 4.0, max_seconds: float = 8.0,
                 recentre: bool = True) -> list[Clip]:
    """Cuts a clip into near-equal snippets of ``min_seconds``..``max_seconds`` (paper: 4-8 s).

    A clip shorter than ``max_seconds`` stays whole (the shipped CMU clips are 1.4-8.5 s);
    a longer one is cut into the fewest pieces no longer than ``max_seconds``, each at least
    ``min_seconds`` when the clip allows. With ``recentre`` each snippet starts at x = y = 0.
    """
    if min_seconds > max_seconds:
        raise ValueError("min_seconds must not exceed max_seconds")
    steps = clip.num_steps
    max_steps = int(round(max_seconds / clip.dt)) + 1
    pieces = max(1, int(np.ceil((steps - 1) / (max_steps - 1))))
    bounds = np.linspace(0, steps - 1, pieces + 1).round().astype(int)
    out = []
    for k in range(pieces):
        a, b = bounds[k], bounds[k + 1] + 1
        qpos = clip.qpos[a:b].copy()
        if recentre:
            qpos[:, :2] -= qpos[0, :2]
        name = clip.name if pieces == 1 else f"{clip.name}-{k}"
        out.append(replace(clip, name=name, qpos=qpos, qvel=clip.qvel[a:b].copy()))
    return out


def save_clips(path: str | Path, clips: list[Clip], **attrs) -> None:
    """Writes clips to one ``.npz`` (see docs/stage1.md "Clip file"), atomically."""
    if not clips:
        raise ValueError("no clips to save")
    arrays: dict[str, np.ndarray] = {
        "names": np.array([c.name for c in clips]),
        "dt": np.array([c.dt for c in clips]),
        "joint_names": np.array(clips[0].joint_names),
    }
    for k, v in attrs.items():
        arrays[f"attr_{k}"] = np.asarray(v)
    for i, c in enumerate(clips):
        arrays[f"qpos_{i}"] = c.qpos
        arrays[f"qvel_{i}"] = c.qvel
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as f:
            np.savez_compressed(f, **arrays)


def load_clips(path: str | Path) -> list[Clip]:
    """Reads clips written by :func:`save_clips` (checked as ``Clip`` checks them; a file
    declaring more than ``MAX_CLIPS_BYTES`` of arrays is refused before decompression)."""
    check_npz(path, MAX_CLIPS_BYTES, "clip file")
    with reading(path, "clip file"), np.load(path, allow_pickle=False) as f:
        names = [str(n) for n in f["names"]]
        joints = tuple(str(n) for n in f["joint_names"])
        return [Clip(name=n, dt=float(f["dt"][i]), qpos=f[f"qpos_{i}"], qvel=f[f"qvel_{i}"],
                     joint_names=joints) for i, n in enumerate(names)]
