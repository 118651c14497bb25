"""Per-player observations, computed for all players at once from MuJoCo arrays.

Paper, Section 2 "Observation and Actuation" and its footnote: proprioception
(joint angles and velocities, world vertical in the root frame, accelerometer,
velocimeter, gyro, end effectors, body height, previous action), the ball, the
goal posts and pitch corners egocentrically, and other players only partially
(position, velocity, orientation, hands and feet, egocentric). The features are
dm_control soccer's (``CoreObservablesAdder``): the egocentric ones are read
from the very sensors dm_control adds to the model. Every column that copies
MuJoCo state (joints, sensors, heights, previous actions) is gathered by one fancy
index into a flat float32 row per player; the rest (appendages, arena points) is
computed into that row. Every key is documented in ``docs/observations.md``.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from gymnasium import spaces

from football_env import constants
from football_env.arrays import MatchArrays, stack_rows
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
#: Keys whose every entry lies in [-1, 1]: the previous (clipped) action, the V2020
#: actuator filter's state (a running average of actions) and a unit axis.
UNIT_KEYS = ("prev_action", "actuator_activation", "world_zaxis")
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
    """World vectors (..., k, d) into each player's root frame (..., 3, 3), d in {2, 3}.

    dm_control ``Entity.global_vector_to_local_frame``: ``vec @ xmat[:d, :d]``.
    """
    d = delta.shape[-1]
    return np.einsum("...kd,...de->...ke", delta, xmat[..., :d, :d])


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
      others_end_effectors: append to each ``teammates`` / ``opponents`` row the other
        player's own ``end_effectors_pos`` (12 columns, in *its* root frame), the
        ``{prefix}_end_effectors_pos`` observable dm_control adds (humanoids only).
    """

    def __init__(self, scene: Scene, include_others: bool = True, include_arena: bool = True,
                 arena_frame: str = "heading", others_end_effectors: bool = False):
        check_choice("arena_frame", arena_frame, ARENA_FRAMES)
        if others_end_effectors and scene.walker_kind != "humanoid":
            raise ValueError("others_end_effectors needs walker='humanoid' (the BoxHead has "
                             "no end effectors)")
        self.arena_frame = arena_frame
        self.scene = scene
        self.include_others = include_others
        self.include_arena = include_arena
        n = scene.num_players
        self.proprio_keys = proprioception_keys(scene)
        index = scene.sensor_index
        self._sensor_idx = {k: np.stack([index[i][k] for i in range(n)])
                            for k in ("end_effectors_pos", "sensors_accelerometer",
                                      "sensors_velocimeter", "sensors_gyro") + BALL_KEYS
                            if k in index[0]}
        self._appendage_body = (np.concatenate([scene.end_effector_body,
                                                scene.head_body[:, None]], axis=1)
                                if scene.walker_kind == "humanoid" else None)
        self._others_idx: dict[str, np.ndarray] = {}
        if include_others:
            team = scene.player_team
            for key, prefix in (("teammates", "teammate"), ("opponents", "opponent")):
                rows = []
                for i in range(n):
                    # dm_control numbers the others of each kind in player order
                    others = [j for j in range(n)
                              if j != i and (team[j] == team[i]) == (key == "teammates")]
                    k = 0
                    player_rows = []
                    while f"{prefix}_{k}_ego_position" in index[i]:
                        parts = [index[i][f"{prefix}_{k}_{f}"] for f in OTHER_PLAYER_FEATURES]
                        if others_end_effectors:
                            parts.append(index[others[k]]["end_effectors_pos"])
                        player_rows.append(np.concatenate(parts))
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
        if include_others:  # a kind with no players (teammates in 1 v 1) has no key at all:
            # zero-size spaces break reshapes downstream (SB3's obs_to_tensor, SuperSuit)
            self.keys += tuple(k for k in PLAYER_KEYS if self._others_idx[k].shape[1])
        self.prev_action = np.zeros((n, scene.num_actuators))
        self._arena_dims = [(k, 3 if k.endswith("_mid") else 2) for k in ARENA_KEYS]
        self._flat_points = np.array([dim == 2 for _, dim in self._arena_dims])
        self._arena_cache: tuple | None = None
        self._layout()

    # ------------------------------------------------------------------ spaces
    def space(self) -> spaces.Dict:
        """The Dict observation space of one player (all players share it).

        Bounds are finite where the value is bounded by construction (``bounds``), else
        infinite (positions, velocities, accelerations, angles past soft joint limits).
        """
        sample = self.build()
        return spaces.Dict({k: spaces.Box(*self.bounds(k, v.shape[1:]), v.shape[1:], np.float32)
                            for k, v in sample.items()})

    def bounds(self, key: str, shape: tuple[int, ...]) -> tuple[np.ndarray, np.ndarray]:
        """(low, high) of one key: [-1, 1] for clipped actions, filtered actuator targets
        and unit axes (``world_zaxis``, the other players' ``ego_orientation`` columns),
        infinite elsewhere."""
        low, high = np.full(shape, -np.inf, np.float32), np.full(shape, np.inf, np.float32)
        if key in UNIT_KEYS:
            low[:], high[:] = -1.0, 1.0
        elif key in PLAYER_KEYS:
            low[..., 6:15], high[..., 6:15] = -1.0, 1.0  # ego_orientation: three unit axes
        return low, high

    # ------------------------------------------------------------------- build
    def _layout(self) -> None:
        """The flat observation row of a player: ``keys`` in order, each ``(start, stop,
        shape)`` in ``slices``; ``_gather`` (n, F) indexes every column that is a copy of
        MuJoCo state into the per-match source vector that ``build_batch_flat``
        concatenates (qpos, qvel, act, sensordata, xpos, xmat, previous actions); the
        computed columns (``appendages_pos`` and the arena points) index 0 and are
        overwritten."""
        s = self.scene
        m, n = s.model, s.num_players
        sizes = (m.nq, m.nv, m.na, m.nsensordata, 3 * m.nbody, 9 * m.nbody,
                 n * s.num_actuators)
        qpos, qvel, act, sensor, xpos, xmat, prev = np.cumsum((0,) + sizes)[:-1]
        root = s.root_body
        columns: dict[str, np.ndarray] = {
            "joints_pos": qpos + s.joint_qpos,
            "joints_vel": qvel + s.joint_qvel,
            "body_height": xpos + 3 * root[:, None] + 2,
            "world_zaxis": xmat + 9 * root[:, None] + np.arange(6, 9),
            "prev_action": prev + s.num_actuators * np.arange(n)[:, None]
            + np.arange(s.num_actuators),
        }
        if s.actuator_act is not None:
            columns["actuator_activation"] = act + s.actuator_act
        for key, idx in self._sensor_idx.items():
            columns[key] = sensor + idx
        shapes = {k: v.shape[1:] for k, v in columns.items()}
        for key, idx in self._others_idx.items():
            columns[key] = sensor + idx.reshape(n, -1)
            shapes[key] = idx.shape[1:]
        computed = dict(self._arena_dims) if self.include_arena else {}
        if self._appendage_body is not None:
            computed["appendages_pos"] = 3 * self._appendage_body.shape[1]
        for key, width in computed.items():  # placeholders, overwritten by build_batch_flat
            columns[key] = np.zeros((n, width), dtype=np.int64)
            shapes[key] = (width,)
        #: key -> (first column, end column, shape of one player's value)
        self.slices: dict[str, tuple[int, int, tuple[int, ...]]] = {}
        start = 0
        for key in self.keys:
            width = columns[key].shape[1]
            self.slices[key] = (start, start + width, shapes[key])
            start += width
        self.size = start
        self._gather = np.concatenate([columns[k] for k in self.keys], axis=1)
        if self.include_arena:
            spans = [np.arange(*self.slices[k][:2]) for k in ARENA_KEYS]
            self._mid_columns = np.concatenate([c for c, f in zip(spans, self._flat_points)
                                                if not f])
            self._flat_columns = np.concatenate([c for c, f in zip(spans, self._flat_points)
                                                 if f])

    def build(self) -> dict[str, np.ndarray]:
        """All players' observations as {key: (n, ...)} float32 arrays."""
        return self.views(self.build_flat())

    def build_flat(self) -> np.ndarray:
        """All players' observations as one (n, ``size``) float32 array, ``keys`` in order."""
        return self.build_batch_flat(MatchArrays.of([self.scene.data]), self.prev_action[None],
                                     [self.arena_points()])[0]

    def views(self, flat: np.ndarray) -> dict[str, np.ndarray]:
        """{key: (..., *shape)} views of flat observation rows (..., ``size``)."""
        lead = flat.shape[:-1]
        return {k: flat[..., a:b] if len(shape) == 1 else flat[..., a:b].reshape(lead + shape)
                for k, (a, b, shape) in self.slices.items()}

    def build_batch(self, arrays: MatchArrays, prev_action: np.ndarray,
                    arena: Sequence[tuple[np.ndarray, np.ndarray]] = ()
                    ) -> dict[str, np.ndarray]:
        """Observations of M replicas of this scene at once: {key: (M, n, ...)} float32
        (views of ``build_batch_flat``).

        ``prev_action`` (M, n, A); ``arena``: each match's ``arena_points()`` (needed with
        ``include_arena``).
        """
        return self.views(self.build_batch_flat(arrays, prev_action, arena))

    def build_batch_flat(self, arrays: MatchArrays, prev_action: np.ndarray,
                         arena: Sequence[tuple[np.ndarray, np.ndarray]] = ()) -> np.ndarray:
        """``build_batch`` as one (M, n, ``size``) float32 array: the state columns in one
        gather from the matches' arrays, then the computed ones."""
        s = self.scene
        m, n = len(arrays), s.num_players
        source = np.concatenate([arrays.qpos, arrays.qvel, arrays.act, arrays.sensordata,
                                 arrays.xpos.reshape(m, -1), arrays.xmat.reshape(m, -1),
                                 prev_action.reshape(m, -1)], axis=1)
        flat = source[:, self._gather].astype(np.float32)
        if self._appendage_body is None and not self.include_arena:
            return flat
        xmat = arrays.xmat[:, s.root_body].reshape(m, n, 3, 3)
        pos = arrays.xpos[:, s.root_body]
        if self._appendage_body is not None:
            a, b, _ = self.slices["appendages_pos"]
            delta = arrays.xpos[:, self._appendage_body] - pos[:, :, None, :]
            flat[..., a:b] = to_egocentric(delta, xmat).reshape(m, n, -1)
        if self.include_arena:
            mids, corners = self._arena(stack_rows([a[0] for a in arena]),
                                        stack_rows([a[1] for a in arena]), pos, xmat)
            flat[..., self._mid_columns] = mids.reshape(m, n, -1)
            flat[..., self._flat_columns] = corners.reshape(m, n, -1)
        return flat

    def arena_points(self) -> tuple[np.ndarray, np.ndarray]:
        """World points of ``ARENA_KEYS`` per player on the current pitch: the goal mids
        (n, 2, 3) and the 2-d goal and field corners (n, 6, 2), in ``ARENA_KEYS`` order."""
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
        split = (points[:, ~self._flat_points], points[:, self._flat_points, :2])
        self._arena_cache = (p, split)
        return split

    def _arena(self, mid_points: np.ndarray, flat_points: np.ndarray, pos: np.ndarray,
               xmat: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Goal mids egocentrically in 3-d (M, n, 2, 3); corners in 2-d (M, n, 6, 2) (heading
        or dm_control frame); both in ``ARENA_KEYS`` order."""
        mids = to_egocentric(mid_points - pos[:, :, None, :], xmat)
        delta = flat_points - pos[:, :, None, :2]
        if self.arena_frame == "heading":
            forward = xmat[..., :2, self.scene.forward_axis]
            norm = np.sqrt(np.einsum("...d,...d->...", forward, forward))[..., None]
            forward = forward / (norm + 1e-9)
            heading = np.empty((*forward.shape[:-1], 2, 2))  # columns: forward, left
            heading[..., :, 0] = forward
            heading[..., 0, 1], heading[..., 1, 1] = -forward[..., 1], forward[..., 0]
            flat = to_egocentric(delta, heading)
        else:
            flat = to_egocentric(delta, xmat)
        return mids, flat
