"""CMU ASF/AMC motion to CMU-humanoid clips (paper, appendix "Motion Capture ...").

The humanoid's 56 hinges carry the ASF bone/DoF names, so an AMC frame maps
onto it by name (as ``dm_control/suite/utils/parse_amc.py`` does for the suite
humanoid): angles in degrees to radians, clipped to the joint ranges. The root:

* position: AMC units times ``LENGTH_TO_METRES`` (0.056444 m for ``length 0.45``),
  rotated Y-up to Z-up (x, y, z) -> (x, -z, y), then scaled by the ratio of the
  model's leg length to the subject's (femur + tibia). dm_control's V2020 model
  is the 2019 model rescaled 1.2x (``rescale_humanoid(walker, 1.2, 1.2, 70)``),
  so this ratio is about 1.2 for typical subjects; without it a 1.2x body takes
  strides 1/1.2 too short for its legs and skates;
* orientation: ``euler2quat(rx, ry, rz)`` (ZYX) premultiplied by a +90 degree
  rotation about x (Y-up to Z-up), as in ``parse_amc``;
* height: shifted per clip so that the feet (the lowest body geoms) touch the
  ground: the 10th percentile over frames of the lowest geom point is put at 0.

The 120 Hz frames are resampled to the control timestep (linear, slerp) and
velocities are central differences (``mj_differentiatePos``).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from dm_control.mujoco import math as mjmath

from baselines.mocap.asf_amc import AMC_FRAME_RATE, Motion, Skeleton, parse_amc, parse_asf
from baselines.mocap.clip import Clip, finite_difference_qvel, resample_qpos
from baselines.mocap.humanoid import ROOT_QPOS, HumanoidKinematics

_Y_UP_TO_Z_UP = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])
_Y_UP_TO_Z_UP_QUAT = mjmath.euler2quat(90, 0, 0)
#: Ground clearance percentile (over frames) of the lowest body point.
GROUND_PERCENTILE = 10.0


def metres_per_unit(skeleton: Skeleton) -> float:
    """Metres per ASF length unit: 0.0254 / ``length`` (0.056444 for the CMU value 0.45)."""
    return 0.0254 / skeleton.length_unit


def model_leg_length(kin: HumanoidKinematics) -> float:
    """Hip-to-ankle length of the model (left femur body to left foot body offsets), metres."""
    m = kin.model
    names = {m.body(b).name.split("/")[-1]: b for b in kin.tracking_bodies}
    return float(np.linalg.norm(m.body_pos[names["ltibia"]])
                 + np.linalg.norm(m.body_pos[names["lfoot"]]))


def subject_leg_length(skeleton: Skeleton) -> float:
    """Femur + tibia length of the subject, metres."""
    bones = skeleton.bones
    return (bones["lfemur"].length + bones["ltibia"].length) * metres_per_unit(skeleton)


def motion_to_qpos(motion: Motion, skeleton: Skeleton, kin: HumanoidKinematics,
                   root_scale: float) -> np.ndarray:
    """AMC frames to walker qpos (T, 63) at the AMC frame rate (no height correction)."""
    order = {c: i for i, c in enumerate(motion.root_order)}
    T = motion.num_frames
    qpos = np.zeros((T, ROOT_QPOS + len(kin.joint_names)))
    xyz = motion.root[:, [order["TX"], order["TY"], order["TZ"]]]
    qpos[:, :3] = xyz @ _Y_UP_TO_Z_UP.T * metres_per_unit(skeleton) * root_scale
    for t in range(T):
        rx, ry, rz = (motion.root[t, order[c]] for c in ("RX", "RY", "RZ"))
        qpos[t, 3:7] = mjmath.mj_quatprod(_Y_UP_TO_Z_UP_QUAT, mjmath.euler2quat(rx, ry, rz))
    for j, name in enumerate(kin.joint_names):
        if name in motion.joints:
            # Unwrap +-180 degree flips of the Euler angles before clipping to the range.
            qpos[:, ROOT_QPOS + j] = np.deg2rad(np.unwrap(motion.joints[name], period=360.0))
    qpos[:, ROOT_QPOS:] = kin.clip_joints(qpos[:, ROOT_QPOS:])
    return qpos


def put_on_ground(qpos: np.ndarray, kin: HumanoidKinematics,
                  percentile: float = GROUND_PERCENTILE) -> np.ndarray:
    """Shifts root height so the ``percentile`` of the per-frame lowest body point is at z = 0."""
    lowest = np.array([kin.lowest_point(kin.forward(q), kin.body_geoms) for q in qpos])
    out = qpos.copy()
    out[:, 2] -= np.percentile(lowest, percentile)
    return out


def load_amc_clip(asf_path: str | Path, amc_path: str | Path, kin: HumanoidKinematics,
                  dt: float | None = None, root_scale: float | None = None) -> Clip:
    """One AMC file as a :class:`Clip` at ``dt`` (default: the scene's control timestep).

    ``root_scale`` defaults to the model-to-subject leg-length ratio (see module docstring).
    """
    skeleton = parse_asf(asf_path)
    motion = parse_amc(amc_path, skeleton)
    dt = kin.scene.control_timestep if dt is None else dt
    if root_scale is None:
        root_scale = model_leg_length(kin) / subject_leg_length(skeleton)
    qpos = motion_to_qpos(motion, skeleton, kin, root_scale)
    qpos = resample_qpos(qpos, 1.0 / AMC_FRAME_RATE, dt)
    qpos = put_on_ground(qpos, kin)
    qvel = finite_difference_qvel(kin.model, kin.qpos_index, kin.qvel_index, qpos, dt)
    return Clip(name=Path(amc_path).stem, dt=dt, qpos=qpos, qvel=qvel,
                joint_names=kin.joint_names)


def find_amc_files(folder: str | Path, names: list[str] | None = None) -> list[tuple[Path, Path]]:
    """(asf, amc) pairs in ``folder`` (``SS_NN.amc`` uses ``SS.asf``), optionally only ``names``."""
    folder = Path(folder)
    pairs = []
    for amc in sorted(folder.glob("*.amc")):
        if names and amc.stem not in names:
            continue
        asf = folder / f"{amc.stem.split('_')[0]}.asf"
        if not asf.exists():
            raise FileNotFoundError(f"{amc}: skeleton {asf.name} not found next to it")
        pairs.append((asf, amc))
    if names:
        missing = set(names) - {amc.stem for _, amc in pairs}
        if missing:
            raise FileNotFoundError(f"clips {sorted(missing)} not found in {folder}")
    return pairs

