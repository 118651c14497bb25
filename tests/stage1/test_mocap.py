"""ASF/AMC parsing and conversion against known values of the CMU files, and dm_control HDF5."""

from __future__ import annotations

import numpy as np
import pytest

from baselines.mocap import (
    LENGTH_TO_METRES,
    HumanoidKinematics,
    cut_snippets,
    dm_control_test_file,
    load_amc_clip,
    load_clips,
    load_hdf5_clips,
    parse_amc,
    parse_asf,
    save_clips,
)
from baselines.mocap.cmu import model_leg_length, subject_leg_length
from football_env.scene import Scene


def test_asf_bones_and_dofs(mocap_dir):
    sk = parse_asf(mocap_dir / "02.asf")
    assert sk.length_unit == 0.45
    assert sk.root_order == ("TX", "TY", "TZ", "RX", "RY", "RZ")
    assert sk.bones["lfemur"].dof == ("rx", "ry", "rz")
    assert sk.bones["ltibia"].dof == ("rx",)
    assert sk.bones["lfemur"].length == pytest.approx(7.59371)
    assert len(sk.joint_names()) == 56


@pytest.mark.parametrize("name,frames", [("02_01", 343), ("10_01", 801), ("11_01", 597)])
def test_amc_frame_counts(mocap_dir, name, frames):
    sk = parse_asf(mocap_dir / f"{name.split('_')[0]}.asf")  # 11.* carry extra comments
    motion = parse_amc(mocap_dir / f"{name}.amc", sk)
    assert motion.num_frames == frames
    assert motion.root.shape == (frames, 6)
    assert len(motion.joints) == 56
    assert motion.root[0] == pytest.approx([10.4194, 16.7048, -30.1003, -2.48972, -9.82194,
                                            -3.00914]) if name == "02_01" else True


@pytest.mark.parametrize("version, head, leg_ratio", [("2019", (1.25, 1.75), (0.85, 1.12)),
                                                     ("2020", (1.5, 2.1), (1.05, 1.35))])
def test_conversion_units_ground_and_limits(mocap_dir, version, head, leg_ratio):
    """Both bodies: the paper's 2019 humanoid (default) and the 1.2x-rescaled 2020 one."""
    kin = HumanoidKinematics(Scene(1, 0, walker_version=version))
    clip = load_amc_clip(mocap_dir / "02.asf", mocap_dir / "02_01.amc", kin)
    # 343 frames at 120 Hz = 2.85 s -> 96 frames at 30 ms.
    assert clip.num_steps == 96 and clip.dt == pytest.approx(0.03)
    assert clip.qpos.shape == (96, 63) and clip.qvel.shape == (96, 62)
    # Every model joint has its AMC channel (same CMU joint names in both versions).
    skeleton_joints = set(parse_asf(mocap_dir / "02.asf").joint_names())
    assert clip.joint_names == kin.joint_names and set(kin.joint_names) <= skeleton_joints
    lo, hi = kin.joint_range.T
    assert np.all(clip.qpos[:, 7:] >= lo - 1e-9) and np.all(clip.qpos[:, 7:] <= hi + 1e-9)
    # Feet near the ground, head up, body upright, walking speed (m/s) in a human range.
    feet = [kin.lowest_point(kin.forward(q), kin.foot_geoms) for q in clip.qpos]
    assert np.percentile(feet, 10) == pytest.approx(0.0, abs=0.03)
    assert max(feet) < 0.4
    names = kin.body_names
    heads = [kin.forward(q).xpos[kin.tracking_bodies[names.index("head")], 2] for q in clip.qpos]
    assert head[0] < np.mean(heads) < head[1]
    speed = np.linalg.norm(clip.qpos[-1, :2] - clip.qpos[0, :2]) / clip.duration
    assert 0.8 < speed < 2.0
    # Root translation scaled by the leg-length ratio (V2020 legs are 1.2x V2019's).
    ratio = model_leg_length(kin) / subject_leg_length(parse_asf(mocap_dir / "02.asf"))
    assert leg_ratio[0] < ratio < leg_ratio[1]
    assert LENGTH_TO_METRES == pytest.approx(0.0254 / 0.45, rel=1e-4)


def test_2020_body_is_the_2019_body_rescaled():
    small, large = (model_leg_length(HumanoidKinematics(Scene(1, 0, walker_version=v)))
                    for v in ("2019", "2020"))
    assert large / small == pytest.approx(1.2, rel=0.02)


def test_velocities_match_positions(mocap_dir, kin):
    clip = load_amc_clip(mocap_dir / "02.asf", mocap_dir / "02_01.amc", kin)
    t = 40
    dq = (clip.qpos[t + 1, 7:] - clip.qpos[t - 1, 7:]) / (2 * clip.dt)
    assert clip.qvel[t, 6:] == pytest.approx(dq, abs=1e-6)
    assert clip.qvel[t, :3] == pytest.approx(
        (clip.qpos[t + 1, :3] - clip.qpos[t - 1, :3]) / (2 * clip.dt), abs=1e-6)


def test_snippets_and_roundtrip(mocap_dir, kin, tmp_path):
    clip = load_amc_clip(mocap_dir / "10.asf", mocap_dir / "10_01.amc", kin)  # 6.7 s
    whole = cut_snippets(clip, 4.0, 8.0)
    assert len(whole) == 1 and whole[0].num_steps == clip.num_steps
    parts = cut_snippets(clip, 1.0, 3.0)
    assert len(parts) == 3
    assert all(p.duration <= 3.0 + 1e-9 for p in parts)
    assert sum(p.num_steps - 1 for p in parts) == clip.num_steps - 1
    assert all(np.allclose(p.qpos[0, :2], 0.0) for p in parts)
    save_clips(tmp_path / "c.npz", parts)
    back = load_clips(tmp_path / "c.npz")
    assert [b.name for b in back] == [p.name for p in parts]
    assert np.array_equal(back[1].qpos, parts[1].qpos)


def test_hdf5_loader_on_dm_control_test_file(kin):
    path = dm_control_test_file()
    assert path.exists()
    raw = load_hdf5_clips(path, kin.joint_names)
    assert [c.name for c in raw] == ["cmuv2019_001", "cmuv2019_002"]
    assert raw[0].dt == pytest.approx(0.05) and raw[0].num_steps == 10
    import h5py

    with h5py.File(path) as f:
        joints = np.asarray(f["cmuv2019_001/walkers/walker_0/joints"]).T
        pos = np.asarray(f["cmuv2019_001/walkers/walker_0/position"]).T
    from baselines.mocap.hdf5 import CMU_MOCAP_JOINTS

    j = kin.joint_names.index("lfemurrz")
    assert raw[0].qpos[:, 7 + j] == pytest.approx(joints[:, CMU_MOCAP_JOINTS.index("lfemurrz")])
    assert raw[0].qpos[:, :3] == pytest.approx(pos)
    resampled = load_hdf5_clips(path, kin.joint_names, dt=0.03)
    assert resampled[0].num_steps == 16  # 0.45 s at 30 ms
    assert resampled[0].qpos[0] == pytest.approx(raw[0].qpos[0])
    assert np.allclose(np.linalg.norm(resampled[0].qpos[:, 3:7], axis=1), 1.0)
