"""Kinematic view of the CMU humanoid of a one-walker ``football_env.scene.Scene``.

Everything Stage 1 needs from the model: joint names and ranges in actuator
(alphabetical) order, the joint-target to control mapping of
``CMUHumanoidPositionControlled.cmu_pose_to_actuation``, and the per-frame
features of dm_control's reference-pose tasks (``tasks/reference_pose/utils.get_features``):
joints, joint velocities, tracking-body positions and quaternions, centre of
mass and egocentric appendages. A private ``MjData`` is used, so computing
reference features never disturbs a running simulation.
"""

from __future__ import annotations

import mujoco
import numpy as np

from football_env.scene import Scene

#: Root (free joint) coordinates at the front of a clip's qpos / qvel.
ROOT_QPOS, ROOT_QVEL = 7, 6


class HumanoidKinematics:
    """Index arrays and forward kinematics for walker 0 of ``scene``."""

    def __init__(self, scene: Scene):
        if scene.walker_kind != "humanoid":
            raise ValueError("Stage 1 needs the CMU humanoid walker")
        self.scene = scene
        m = self.model = scene.model
        self.data = mujoco.MjData(m)
        self.qpos_index = np.concatenate(
            [scene.root_qpos[0] + np.arange(ROOT_QPOS), scene.joint_qpos[0]])
        self.qvel_index = np.concatenate(
            [scene.root_qvel[0] + np.arange(ROOT_QVEL), scene.joint_qvel[0]])
        joints = m.actuator_trnid[scene.actuator_ids[0], 0]
        if not np.array_equal(m.jnt_qposadr[joints], scene.joint_qpos[0]):
            raise RuntimeError("actuators and observable joints are not in the same order")
        self.joint_names = tuple(m.joint(j).name.split("/")[-1] for j in joints)
        self.joint_range = m.jnt_range[joints].copy()
        self.root_body = int(scene.root_body[0])
        self.frame_body = int(scene.frame_body[0])
        self.tracking_bodies = np.array(
            [b for b in range(m.nbody) if b != self.root_body and self._below_root(b)])
        self.appendage_bodies = np.concatenate(
            [scene.end_effector_body[0], scene.head_body[:1]])
        geoms = np.flatnonzero(np.isin(m.geom_bodyid, self.tracking_bodies)
                               | (m.geom_bodyid == self.root_body))
        self.body_geoms = geoms[m.geom_contype[geoms] | m.geom_conaffinity[geoms] > 0]
        names = {m.body(b).name.split("/")[-1]: b for b in self.tracking_bodies}
        foot = [names[n] for n in ("lfoot", "rfoot", "ltoes", "rtoes") if n in names]
        self.foot_geoms = self.body_geoms[np.isin(m.geom_bodyid[self.body_geoms], foot)]
        self.body_names = tuple(m.body(b).name.split("/")[-1] for b in self.tracking_bodies)

    def _below_root(self, body: int) -> bool:
        while body > 0:
            if body == self.root_body:
                return True
            body = int(self.model.body_parentid[body])
        return False

    # ---------------------------------------------------------------- controls
    def pose_to_ctrl(self, joints: np.ndarray) -> np.ndarray:
        """Joint targets (..., 56) to [-1, 1] controls (``cmu_pose_to_actuation``)."""
        lo, hi = self.joint_range[:, 0], self.joint_range[:, 1]
        return (2.0 * np.asarray(joints) - (hi + lo)) / (hi - lo)

    def clip_joints(self, joints: np.ndarray) -> np.ndarray:
        """Joint angles clipped to the model's joint ranges."""
        return np.clip(joints, self.joint_range[:, 0], self.joint_range[:, 1])

    # -------------------------------------------------------------- kinematics
    def set_state(self, data: mujoco.MjData, qpos: np.ndarray, qvel: np.ndarray) -> None:
        """Writes a walker qpos (63,) / qvel (62,) into ``data`` (other bodies untouched)."""
        data.qpos[self.qpos_index] = qpos
        data.qvel[self.qvel_index] = qvel

    def forward(self, qpos: np.ndarray, qvel: np.ndarray | None = None) -> mujoco.MjData:
        """Positions (and CoM) of the private data at ``qpos``."""
        d = self.data
        self.set_state(d, qpos, np.zeros(len(self.qvel_index)) if qvel is None else qvel)
        mujoco.mj_kinematics(self.model, d)
        mujoco.mj_comPos(self.model, d)
        return d

    def lowest_point(self, data: mujoco.MjData, geoms: np.ndarray) -> float:
        """Lowest world z over ``geoms`` (sphere, capsule, box, ellipsoid; others by rbound)."""
        m = self.model
        z = data.geom_xpos[geoms, 2]
        size = m.geom_size[geoms]
        rz = data.geom_xmat[geoms].reshape(-1, 3, 3)[:, 2, :]  # world z of each local axis
        kind = m.geom_type[geoms]
        extent = m.geom_rbound[geoms].copy()
        sphere = kind == mujoco.mjtGeom.mjGEOM_SPHERE
        extent[sphere] = size[sphere, 0]
        capsule = kind == mujoco.mjtGeom.mjGEOM_CAPSULE
        extent[capsule] = size[capsule, 0] + size[capsule, 1] * np.abs(rz[capsule, 2])
        box = (kind == mujoco.mjtGeom.mjGEOM_BOX) | (kind == mujoco.mjtGeom.mjGEOM_ELLIPSOID)
        extent[box] = np.abs(rz[box] * size[box]).sum(-1)
        return float(np.min(z - extent))

    def features(self, qpos: np.ndarray, qvel: np.ndarray) -> dict[str, np.ndarray]:
        """dm_control ``get_features`` for a whole trajectory (T, 63) / (T, 62)."""
        T = len(qpos)
        nb = len(self.tracking_bodies)
        out = {
            "position": np.empty((T, 3)), "quaternion": np.empty((T, 4)),
            "joints": np.asarray(qpos[:, ROOT_QPOS:], dtype=np.float64),
            "joints_velocity": np.asarray(qvel[:, ROOT_QVEL:], dtype=np.float64),
            "center_of_mass": np.empty((T, 3)), "body_positions": np.empty((T, nb, 3)),
            "body_quaternions": np.empty((T, nb, 4)),
            "appendages": np.empty((T, len(self.appendage_bodies), 3)),
        }
        for t in range(T):
            d = self.forward(qpos[t], qvel[t])
            self.read_features(d, out, t)
        return out

    def read_features(self, d: mujoco.MjData, out: dict[str, np.ndarray], t: int) -> None:
        """Fills row ``t`` of the pose features of ``out`` from ``d`` (after kinematics)."""
        root = self.root_body
        out["position"][t] = d.xpos[root]
        out["quaternion"][t] = d.xquat[root]
        out["center_of_mass"][t] = d.subtree_com[self.frame_body]
        out["body_positions"][t] = d.xpos[self.tracking_bodies]
        out["body_quaternions"][t] = d.xquat[self.tracking_bodies]
        xmat = d.xmat[root].reshape(3, 3)
        out["appendages"][t] = (d.xpos[self.appendage_bodies] - d.xpos[root]) @ xmat
