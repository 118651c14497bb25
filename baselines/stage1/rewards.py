"""The CoMic tracking reward (Hasenclever et al. 2020), as in dm_control.

Paper, Section 3.2: "The reward function for tracking was the same as that used
in [Hasenclever et al. 2020]", i.e. ``comic_reward_fn`` of
``dm_control/locomotion/tasks/reference_pose/rewards.py``: half the termination
reward ``1 - error / threshold`` plus half the multi-term pose reward
``0.1 exp(-10 d_com) + 1.0 exp(-0.1 d_jvel) + 0.15 exp(-40 d_app) + 0.65 exp(-2 d_quat)``.
At a perfect match it is 0.5 + 0.5 * 1.9 = 1.45 (``COMIC_MAX``); ``normalise=True``
divides by it so a perfect match scores 1.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

COMIC_MAX = 0.5 * 1.0 + 0.5 * (0.1 + 1.0 + 0.15 + 0.65)
#: The channels of ``comic_reward``, in its order.
COMIC_CHANNELS = ("appendages", "body_quaternions", "center_of_mass", "joints_velocity",
                  "termination")


def bounded_quat_dist(source: np.ndarray, target: np.ndarray) -> np.ndarray:
    """Quaternion distance bounded by pi/2 (dm_control ``bounded_quat_dist``), shape (..., 1)."""
    source = source / np.linalg.norm(source, axis=-1, keepdims=True)
    target = target / np.linalg.norm(target, axis=-1, keepdims=True)
    dist = np.minimum(1.0, 2 * np.einsum("...i,...i", source, target) ** 2 - 1)
    return 0.5 * np.arccos(dist)[..., np.newaxis]


def termination_error(walker: Mapping[str, np.ndarray], reference: Mapping[str, np.ndarray],
                      body_error_multiplier: float = 1.0) -> float:
    """dm_control ``_compute_termination_error``: mean |body pos| and mean |joint| errors."""
    error_joints = np.mean(np.abs(reference["joints"] - walker["joints"]))
    error_bodies = np.mean(np.abs(reference["body_positions"] - walker["body_positions"]))
    return float(0.5 * body_error_multiplier * error_bodies + 0.5 * error_joints)


def comic_reward(walker: Mapping[str, np.ndarray], reference: Mapping[str, np.ndarray],
                 error: float, threshold: float = 0.3,
                 normalise: bool = False) -> tuple[float, dict[str, float]]:
    """CoMic reward and its five channels (already weighted by 0.5 as dm_control reports them)."""
    com = np.sum((walker["center_of_mass"] - reference["center_of_mass"]) ** 2)
    jvel = np.sum((walker["joints_velocity"] - reference["joints_velocity"]) ** 2)
    app = np.sum((walker["appendages"] - reference["appendages"]) ** 2)
    quat = np.sum(bounded_quat_dist(walker["body_quaternions"],
                                    reference["body_quaternions"]) ** 2)
    terms = {
        "appendages": 0.15 * np.exp(-40.0 * app),
        "body_quaternions": 0.65 * np.exp(-2.0 * quat),
        "center_of_mass": 0.1 * np.exp(-10.0 * com),
        "joints_velocity": 1.0 * np.exp(-0.1 * jvel),
        "termination": 1.0 - error / threshold,
    }
    channels = {k: float(0.5 * v) for k, v in terms.items()}
    reward = sum(channels.values())
    if normalise:
        reward /= COMIC_MAX
    return float(reward), channels
