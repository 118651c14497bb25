"""Per-player observations, computed for all players at once from MuJoCo arrays.

Paper, Section 2 "Observation and Actuation" and its footnote: proprioception
(joint angles and velocities, world vertical in the root frame, accelerometer,
velocimeter, gyro, end effectors, body height, previous action), the ball, the
goal posts and pitch corners egocentrically, and other players only partially
(position, velocity, orientation, hands and feet, egocentric). The features are
dm_control soccer's (``CoreObservablesAdder``): the egocentric ones are read
from the very sensors dm_control adds to the model, gathered with one fancy
index per group. Every key is documented in ``docs/observations.md``.
"""

from __future__ import annotations

import numpy as np
from gymnasium import spaces

from football_env import constants
from football_env.scene import Scene
from football_env.validation import check_choice

#: Egocentric arena points in dm_control's clockwise order, as seen by the home
#: team (names are relative to a player facing the opponent goal).
ARENA_KEYS = (
    "team_goal_back_right",
    "team_goal_mid",
    "team_goal_front_left",
    "field_front_left",
    "opponent_goal_back_left",
    "opponent_goal_mid",
    "opponent_goal_front_right",
    "field_back_right",
)
BALL_KEYS = ("ball_ego_position", "ball_ego_linear_velocity", "ball_ego_angular_velocity")
#: Features of one other player, in the order they fill a row of ``teammates`` / ``opponents``.
OTHER_PLAYER_FEATURES = ("ego_position", "ego_linear_velocity", "ego_orientation",
                         "ego_end_effectors_pos")
PLAYER_KEYS = ("teammates", "opponents")
ARENA_FRAMES = ("heading", "dm_control")


def proprioception_keys(scene: Scene) -> tuple[str, ...]:
    """Proprioceptive keys of this scene's walker, in flattening order."""
    keys = ["joints_pos", "joints_vel"]
    if scene.actuator_act is not None:
        keys.append("actuator_activation")
    keys.append("body_height")
    if scene.walker_kind == "humanoid":
        keys += ["end_effectors_pos", "appendages_pos"]
    keys += ["world_zaxis", "sensors_accelerometer", "sensors_velocimeter", "sensors_gyro",
             "prev_action"]
    return tuple(keys)


def to_egocentric(delta: np.ndarray, xmat: np.ndarray) -> np.ndarray:
    """World vectors (n, k, d) into each player's root frame (n, 3, 3), d in {2, 3}.

    dm_control ``Entity.global_vector_to_local_frame``: ``vec @ xmat[:d, :d]``.
    """
    d = delta.shape[-1]
    return np.einsum("nkd,nde->nke", delta, xmat[:, :d, :d])


class ObservationBuilder:
    """Builds every player's observation in one vectorised pass.

    Args:
      scene: the compiled scene.
      include_others: add ``teammates`` / ``opponents`` arrays (football).
      include_arena: add goals and field corners (football, shoot).
      arena_frame: frame of the 2-d goal-corner and field-corner keys. "heading"
        (default): (forward, left) in the player's heading frame, the root's
        forward axis projected on the ground, so the points are exactly
        determined as the paper says (Section 2 footnote). "dm_control": dm_control's
        ``xy @ xmat[:2, :2]``, which for the Y-up CMU root mixes the lateral offset
        with a lean-scaled forward offset.
    """

    def __init__(self, scene: Scene, include_others: bool = True, include_arena: bool = True,
                 arena_frame: str = "heading"):
        check_choice("arena_frame", arena_frame, ARENA_FRAMES)
        self.arena_frame = arena_frame
        self.scene = scene
        self.include_others = include_others
        self.include_arena = include_arena
        n = scene.num_players
        self.proprio_keys = proprioception_keys(scene)
        index = scene.sensor_index
        self._sensor_keys = [k for k in ("end_effectors_pos", "sensors_accelerometer",
                                         "sensors_velocimeter", "sensors_gyro") + BALL_KEYS
                             if k in index[0]]
        self._sensor_idx = {k: np.stack([index[i][k] for i in range(n)])
                            for k in self._sensor_keys}
        self._appendage_body = (np.concatenate([scene.end_effector_body,
                                                scene.head_body[:, None]], axis=1)
                                if scene.walker_kind == "humanoid" else None)
        self._others_idx: dict[str, np.ndarray] = {}
        if include_others:
            for key, prefix in (("teammates", "teammate"), ("opponents", "opponent")):
                rows = []
                for i in range(n):
                    k = 0
                    player_rows = []
                    while f"{prefix}_{k}_ego_position" in index[i]:
                        player_rows.append(np.concatenate(
                            [index[i][f"{prefix}_{k}_{f}"] for f in OTHER_PLAYER_FEATURES]))
                        k += 1
                    rows.append(player_rows)
                counts = {len(r) for r in rows}
                if len(counts) != 1:
                    raise ValueError("players see different numbers of others")
                count = counts.pop()
                self._others_idx[key] = (np.asarray(rows, dtype=np.int64) if count
                                         else np.zeros((n, 0, 0), dtype=np.int64))
            # with no teammates (1 v 1) the empty array keeps the opponents' row width
            width = max(v.shape[2] for v in self._others_idx.values() if v.shape[1])
            for key, idx in self._others_idx.items():
                if idx.shape[1] == 0:
                    self._others_idx[key] = np.zeros((n, 0, width), dtype=np.int64)
        self.keys = self.proprio_keys + (BALL_KEYS if "ball_ego_position" in index[0] else ())
        if include_arena:
            self.keys += ARENA_KEYS
        if include_others:
            self.keys += PLAYER_KEYS
        self.prev_action = np.zeros((n, scene.num_actuators))
        self._arena_dims = [(k, 3 if k.endswith("_mid") else 2) for k in ARENA_KEYS]
        self._flat_points = np.array([dim == 2 for _, dim in self._arena_dims])
        self._arena_cache: tuple | None = None

    # ------------------------------------------------------------------ spaces
    def space(self) -> spaces.Dict:
        """The Dict observation space of one player (all players share it)."""
        sample = self.build()
        return spaces.Dict({k: spaces.Box(-np.inf, np.inf, v.shape[1:], np.float32)
                            for k, v in sample.items()})

    # ------------------------------------------------------------------- build
    def build(self) -> dict[str, np.ndarray]:
        """All players' observations as {key: (n, ...)} float32 arrays."""
        s, d = self.scene, self.scene.data
        xmat = d.xmat[s.root_body].reshape(-1, 3, 3)
        pos = d.xpos[s.root_body]
        out: dict[str, np.ndarray] = {
            "joints_pos": d.qpos[s.joint_qpos],
            "joints_vel": d.qvel[s.joint_qvel],
        }
        if s.actuator_act is not None:
            out["actuator_activation"] = d.act[s.actuator_act]
        out["body_height"] = pos[:, 2:3]
        sensordata = d.sensordata
        for key in self._sensor_keys:
            out[key] = sensordata[self._sensor_idx[key]]
        if self._appendage_body is not None:
            delta = d.xpos[self._appendage_body] - pos[:, None, :]
            out["appendages_pos"] = to_egocentric(delta, xmat).reshape(len(pos), -1)
        out["world_zaxis"] = xmat[:, 2, :]
        out["prev_action"] = self.prev_action
        if self.include_arena:
            out.update(self._arena(pos, xmat))
        for key, idx in self._others_idx.items():
            out[key] = sensordata[idx]
        return {k: np.asarray(out[k], dtype=np.float32) for k in self.keys}

    def _arena_points(self) -> np.ndarray:
        """(n, 8, 3) world points of ``ARENA_KEYS`` per player; 2-d points have z = 0."""
        p = self.scene.pitch
        if self._arena_cache is not None and self._arena_cache[0] is p:
            return self._arena_cache[1]
        depth, half_goal, height = constants.GOAL_SIZE
        L = p.half_length
        fx, fy = p.field_half_length, p.field_half_width
        home = [(-L, -half_goal, 0), (-L + depth, 0, height), (-L + 2 * depth, half_goal, 0)]
        away = [(L, half_goal, 0), (L - depth, 0, height), (L - 2 * depth, -half_goal, 0)]
        home_view = np.array(home + [(fx, fy, 0)] + away + [(-fx, -fy, 0)], dtype=float)
        away_view = np.concatenate([home_view[4:], home_view[:4]])
        points = np.where(self.scene.player_team[:, None, None] == 0, home_view, away_view)
        self._arena_cache = (p, points)
        return points

    def _arena(self, pos: np.ndarray, xmat: np.ndarray) -> dict[str, np.ndarray]:
        """Goal mids egocentrically in 3-d; corners in 2-d (heading or dm_control frame)."""
        delta = self._arena_points() - pos[:, None, :]
        mids = to_egocentric(delta[:, ~self._flat_points], xmat)
        if self.arena_frame == "heading":
            forward = xmat[:, :2, self.scene.forward_axis]
            forward = forward / (np.sqrt(np.einsum("nd,nd->n", forward, forward))[:, None] + 1e-9)
            heading = np.empty((len(pos), 2, 2))  # columns: forward, left
            heading[:, :, 0] = forward
            heading[:, 0, 1], heading[:, 1, 1] = -forward[:, 1], forward[:, 0]
            flat = to_egocentric(delta[:, self._flat_points, :2], heading)
        else:
            flat = to_egocentric(delta[:, self._flat_points, :2], xmat)
        out, k_flat, k_mid = {}, 0, 0
        for key, dim in self._arena_dims:
            if dim == 2:
                out[key], k_flat = flat[:, k_flat], k_flat + 1
            else:
                out[key], k_mid = mids[:, k_mid], k_mid + 1
        return out
