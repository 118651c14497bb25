"""dm_control's HDF5 mocap format (``dm_control/locomotion/mocap/loader.HDF5TrajectoryLoader``).

Each top-level group is one trajectory with attribute ``dt`` and
``walkers/walker_0/{position (3,T), quaternion (4,T), joints (56,T),
velocity (3,T), angular_velocity (3,T), joints_velocity (56,T), ...}``; the
joints are in dm_control's canonical CMU order (``cmu_humanoid._CMU_MOCAP_JOINTS``)
and are reordered here to actuator order. Velocities are kept as dm_control
writes them into the free joint (``reference_pose.utils.set_walker``). This
reads the ``cmu_2020`` release (made for the V2020 model) and dm_control's
own ``test_trajectories.h5`` (V2019 model, dt = 0.05 s).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from dm_control.locomotion.walkers import cmu_humanoid

from baselines.common.files import reading
from baselines.mocap.clip import MAX_CLIP_STEPS, Clip, check_clip_dt, resample_qpos

#: dm_control's canonical CMU joint order of the HDF5 ``joints`` arrays.
CMU_MOCAP_JOINTS: tuple[str, ...] = tuple(cmu_humanoid._CMU_MOCAP_JOINTS)
#: Rows of each walker dataset read (its shape is (rows, T)).
_ROWS = {"position": 3, "quaternion": 4, "joints": len(CMU_MOCAP_JOINTS), "velocity": 3,
         "angular_velocity": 3, "joints_velocity": len(CMU_MOCAP_JOINTS)}


def dm_control_test_file() -> Path:
    """Path of ``test_trajectories.h5`` shipped inside the dm_control package."""
    from dm_control.locomotion import mocap

    return Path(mocap.__file__).parent / "test_trajectories.h5"


def load_hdf5_clips(path: str | Path, joint_names: tuple[str, ...], dt: float | None = None,
                    keys: list[str] | None = None) -> list[Clip]:
    """Trajectories of walker 0 in a dm_control HDF5 file as clips (resampled to ``dt``)."""
    from baselines.common.extras import require

    h5py = require("h5py", "to read dm_control HDF5 mocap files")

    order = [CMU_MOCAP_JOINTS.index(n) for n in joint_names]
    clips = []
    with reading(path, "dm_control HDF5 mocap file"), h5py.File(path, "r") as f:
        for key in keys or sorted(f.keys()):
            group = f[key]
            walker = group["walkers/walker_0"]
            where = f"{path}: trajectory {key!r}"
            source_dt = check_clip_dt(group.attrs["dt"], where)
            target = source_dt if dt is None else check_clip_dt(dt, "dt")
            # shapes (declared, nothing read yet) and the resampled length are bounded
            # before any array is read or allocated
            steps = {walker[name].shape[1:] for name in _ROWS}
            for name, rows in _ROWS.items():
                shape = walker[name].shape
                if len(shape) != 2 or shape[0] != rows or shape[1] > MAX_CLIP_STEPS:
                    raise ValueError(f"{where}: dataset {name!r} has shape {shape}, expected "
                                     f"({rows}, T) with T <= {MAX_CLIP_STEPS}")
            if len(steps) != 1:
                raise ValueError(f"{where}: datasets disagree on the number of steps "
                                 f"({sorted(steps)})")
            if (steps.pop()[0] - 1) * source_dt / target >= MAX_CLIP_STEPS:
                raise ValueError(f"{where}: resampled to dt={target} it would have more "
                                 f"than {MAX_CLIP_STEPS} steps")

            def field(name, w=walker, where=where):
                value = np.asarray(w[name], dtype=np.float64).T
                finite = np.isfinite(value).all(axis=1)
                if not finite.all():
                    raise ValueError(f"{where}: dataset {name!r} has NaN or inf values "
                                     f"(first at step {int(np.argmin(finite))})")
                return value

            qpos = np.concatenate(
                [field("position"), field("quaternion"), field("joints")[:, order]], axis=1)
            qvel = np.concatenate(
                [field("velocity"), field("angular_velocity"),
                 field("joints_velocity")[:, order]], axis=1)
            if abs(target - source_dt) > 1e-9:
                qpos_new = resample_qpos(qpos, source_dt, target)
                src_t = np.arange(len(qvel)) * source_dt
                new_t = np.arange(len(qpos_new)) * target
                qvel = np.stack([np.interp(new_t, src_t, qvel[:, i])
                                 for i in range(qvel.shape[1])], axis=1)
                qpos = qpos_new
            clips.append(Clip(name=key, dt=target, qpos=qpos, qvel=qvel,
                              joint_names=tuple(joint_names)))
    return clips
