"""The compiled MuJoCo scene: pitch, goals, ball-only field walls, ball, walkers.

The scene is composed once from dm_control's own soccer entities (``Pitch``
with ``field_box=True``, ``regulation_soccer_ball``, soccer ``Humanoid`` /
``BoxHead``, ``MultiturnTask``, which also adds dm_control's egocentric
sensors) and compiled once. Everything per episode (pitch size, wall, field-box
and goal placement, initial poses) is written into ``model`` / ``data`` in
place: a reset never recompiles (compiling takes seconds, a reset in place
well under a millisecond).

The hot path only touches the raw ``mujoco.MjModel`` / ``mujoco.MjData`` and
the index arrays computed here.
"""

from __future__ import annotations

import colorsys
import copy
import functools
from collections.abc import Callable
from dataclasses import dataclass

import mujoco
import numpy as np
from dm_control import mjcf
from dm_control.locomotion import soccer
from dm_control.locomotion.soccer import pitch as dm_pitch
from dm_control.locomotion.soccer import team as dm_team

from football_env import constants
from football_env.validation import check_choice, check_pitch_half_size, check_timesteps
from football_env.walkers import WALKER_KINDS, WALKER_VERSIONS, make_walker

# Bodies whose ground contact does not count as a fall: the tibia and below
# (appendix "Behavior Statistics": fallen = a body part above the tibia touches
# the ground).
_LOWER_LEG_BODIES = ("ltibia", "rtibia", "lfoot", "rfoot", "ltoes", "rtoes")
_SENSORS_OFF = int(mujoco.mjtDisableBit.mjDSBL_SENSOR)
#: MuJoCo warnings that mean the simulation blew up.
INSTABILITY_WARNINGS = (mujoco.mjtWarning.mjWARN_BADQACC, mujoco.mjtWarning.mjWARN_BADQPOS,
                        mujoco.mjtWarning.mjWARN_BADQVEL, mujoco.mjtWarning.mjWARN_BADCTRL)
#: Their counters as one slice of ``MjData.warning.number`` (MuJoCo numbers them
#: consecutively).
_INSTABILITY_SLICE = slice(min(map(int, INSTABILITY_WARNINGS)),
                           max(map(int, INSTABILITY_WARNINGS)) + 1)
assert _INSTABILITY_SLICE.stop - _INSTABILITY_SLICE.start == len(INSTABILITY_WARNINGS)
#: The ``MjModel`` fields of the pitch that the simulation reads (the others are visuals).
_PHYSICS_PITCH_FIELDS = ("body_pos", "geom_size", "geom_aabb", "geom_rbound")


class _ModelSlot:
    """Which scene's pitch a (possibly shared) ``MjModel`` currently holds."""

    def __init__(self, owner: Scene):
        self.owner = owner


@dataclass(frozen=True)
class PitchGeometry:
    """Geometry of the current episode's pitch (all in metres).

    ``half_length`` / ``half_width`` are the arena half extents to the
    hoardings (dm_control ``Pitch.size``); the field (where the ball stays) is
    inset by one goal depth on each side (dm_control ``Pitch._field``).
    """

    half_length: float
    half_width: float
    goal_size: tuple[float, float, float] = constants.GOAL_SIZE

    @property
    def field_half_length(self) -> float:
        return self.half_length - 2 * self.goal_size[0]

    @property
    def field_half_width(self) -> float:
        return self.half_width - 2 * self.goal_size[0]

    def as_dict(self) -> dict[str, float]:
        """Full extents of the field and goal mouth, as recordings and analyses use them."""
        return {
            "length": 2 * self.field_half_length,
            "width": 2 * self.field_half_width,
            "goal_width": 2 * self.goal_size[1],
            "goal_height": 2 * self.goal_size[2],
            "arena_length": 2 * self.half_length,
            "arena_width": 2 * self.half_width,
        }


def near_goal(ball_x: np.ndarray | float, half_length: np.ndarray | float, distance: float
              ) -> np.ndarray:
    """Whether balls at ``ball_x`` (along the pitch) are within ``distance`` (m) of a goal box
    of pitches of ``half_length``."""
    return np.abs(ball_x) > half_length - 2 * constants.GOAL_SIZE[0] - distance


def half_size_from_area(area: float) -> tuple[float, float]:
    """Arena half extents for a total area at dm_control's aspect ratio (``_area_to_size``)."""
    ratio = constants.PITCH_ASPECT_RATIO
    length, width = np.sqrt([area / ratio, area * ratio]) / 2.0
    return float(length), float(width)


#: MuJoCo arena (bytes) per player and for the rest of the scene: a measured worst case
#: with margin (``docs/observations.md``, "Memory"). The arena holds contacts,
#: constraints and the solver's work space; dm_control's njmax / nconmax defaults
#: (400 / 200 per player) make MuJoCo reserve dense matrices instead (5.4 GB for 11 v 11).
ARENA_BYTES_PER_PLAYER = 2 << 20
ARENA_BASE_BYTES = 16 << 20


def arena_bytes(num_players: int) -> int:
    """MuJoCo ``<size memory>`` for a scene of ``num_players`` walkers."""
    return ARENA_BASE_BYTES + ARENA_BYTES_PER_PLAYER * num_players


def _isolate_geom(worldbody, geom, name: str):
    """Moves a world geom into its own static body so it can be moved in place.

    Geoms of the world body share one compiled bounding-volume tree; a geom in
    a body of its own is placed through ``model.body_pos`` instead.
    """
    attributes = geom.get_attributes()
    pos = attributes.pop("pos", (0.0, 0.0, 0.0))
    attributes.pop("name", None)
    geom.remove()
    body = worldbody.add("body", name=name, pos=pos)
    body.add("geom", name=name + "_geom", **attributes)
    return body


class Scene:
    """One compiled scene with ``num_home`` + ``num_away`` walkers and a ball.

    Attributes:
      model, data: the raw MuJoCo structures (shared by every layer above).
      num_players: walkers in the scene, home players first.
      player_team: (n,) 0 for home, 1 for away.
    """

    def __init__(
        self,
        num_home: int,
        num_away: int,
        walker: str = "humanoid",
        walker_version: str = "2019",
        physics_timestep: float = constants.PHYSICS_TIMESTEP,
        control_timestep: float = constants.CONTROL_TIMESTEP,
    ):
        if num_home < 0 or num_away < 0 or num_home + num_away < 1:
            raise ValueError(f"need at least one player, got {num_home} home, {num_away} away")
        check_choice("walker", walker, WALKER_KINDS)
        if walker == "humanoid":
            check_choice("walker_version", walker_version, WALKER_VERSIONS)
        elif walker_version != "2019":  # the default: BoxHead has one body, no versions
            raise ValueError(f"walker_version applies to walker='humanoid' only; BoxHead has "
                             f"one body: leave walker_version at its default, got "
                             f"{walker_version!r}")
        physics_timestep, control_timestep = check_timesteps(physics_timestep, control_timestep)
        self.num_home, self.num_away = num_home, num_away
        self.num_players = num_home + num_away
        self.walker_kind = walker
        self.walker_version = walker_version
        arena = soccer.Pitch(
            size=constants.BUILD_HALF_SIZE, goal_size=constants.GOAL_SIZE, field_box=True
        )
        # dm_control soccer's balls: the regulation ball (0.117 m, 0.45 kg) for humanoids and
        # its default ``SoccerBall`` (0.35 m, 0.045 kg) for BoxHeads, whose 0.35 m wheel
        # jams a regulation ball under it (``soccer.load``)
        ball = soccer.regulation_soccer_ball() if walker == "humanoid" else soccer.SoccerBall()
        players, walkers = [], []
        for i in range(self.num_players):
            team = "home" if i < num_home else "away"
            index = i if i < num_home else i - num_home
            w = make_walker(walker, walker_version, team, index, name=f"{team}_{index}")
            team_enum = dm_team.Team.HOME if team == "home" else dm_team.Team.AWAY
            players.append(soccer.Player(team_enum, w))
            walkers.append(w)
        task = soccer.MultiturnTask(
            players=players, arena=arena, ball=ball, control_timestep=control_timestep
        )
        root = task.root_entity.mjcf_model
        root.option.timestep = physics_timestep
        # MuJoCo's arena sized for this scene instead of dm_control's per-player njmax /
        # nconmax, whose dense-solver estimate allocates gigabytes for 11 v 11 (see
        # ``arena_bytes``); MuJoCo then bounds contacts and constraints by memory alone.
        root.size.njmax = None
        root.size.nconmax = None
        root.size.memory = str(arena_bytes(self.num_players))
        # dm_control's Physics runs a forward pass at build with every walker at the
        # origin: a pile-up of them all, beyond any arena sized for play (11 v 11 warned
        # mjWARN_CNSTRFULL). Contacts are off for that pass only; moving the walkers apart
        # instead would change MuJoCo's qpos0-dependent constants and the trajectories.
        root.option.flag.contact = "disable"
        worldbody = root.worldbody
        wall_bodies = [_isolate_geom(worldbody, g, f"hoarding_wall_{i}")
                       for i, g in enumerate(arena._walls)]
        box_bodies = [_isolate_geom(worldbody, g, f"field_box_{i}")
                      for i, g in enumerate(arena._field_box)]
        physics = mjcf.Physics.from_mjcf_model(root)
        self._physics = physics  # keeps dm_control's binding alive for index lookups
        self.model: mujoco.MjModel = physics.model.ptr
        self.data: mujoco.MjData = physics.data.ptr
        self.model.opt.disableflags &= ~int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
        self.physics_timestep = physics_timestep
        self.control_timestep = control_timestep
        self.n_substeps = int(round(control_timestep / physics_timestep))
        self._index(physics, arena, ball, walkers, wall_bodies, box_bodies)
        self.pitch = PitchGeometry(*constants.BUILD_HALF_SIZE)
        self._slot = _ModelSlot(self)
        self._record_pitch()

    # ----------------------------------------------------------------- replicas
    def replica(self, share_model: bool = False) -> Scene:
        """Another scene of the same composition, without recompiling: its own ``MjData``
        on a copy of this compiled model or, with ``share_model``, on this very model.

        Scenes sharing a model must be simulated one at a time (e.g. by one thread):
        each keeps its own pitch (the model rows ``set_pitch`` writes) and writes it
        back into the model before it simulates (``activate``), so a replica steps
        bit-identically to a scene compiled on its own (``football_env.vector``).
        """
        new = copy.copy(self)  # shares the read-only index arrays
        if not share_model:
            new.model = copy.copy(self.model)
            new._slot = _ModelSlot(new)
        new.data = mujoco.MjData(new.model)
        new.set_pitch(self.pitch.half_length, self.pitch.half_width)
        return new

    def activate(self) -> None:
        """Writes this scene's pitch into its model if another scene sharing the model
        wrote its own since (a no-op for a scene with a model of its own). Only the rows
        the simulation reads (walls, field box, goals, ground) are written: render a
        scene that shares its model only after ``set_pitch``."""
        if self._slot.owner is self:
            return
        m = self.model
        for field in _PHYSICS_PITCH_FIELDS:
            rows, values = self._pitch_patch[field]
            getattr(m, field)[rows] = values
        self._slot.owner = self

    # ------------------------------------------------------------------ indices
    def _index(self, physics, arena, ball, walkers, wall_bodies, box_bodies) -> None:
        m = self.model
        bind = physics.bind
        self.player_team = np.array([0] * self.num_home + [1] * self.num_away)
        self.ball_body = int(bind(ball.root_body).element_id)
        self.ball_geom = int(bind(ball.geom).element_id)
        ball_joint = mjcf.get_frame_freejoint(ball.mjcf_model)
        self.ball_qpos = int(bind(ball_joint).qposadr)
        self.ball_qvel = int(bind(ball_joint).dofadr)
        self.ground_geom = int(bind(arena.ground_geom).element_id)
        vel_sensor = int(bind(ball.mjcf_model.find("sensor", "linear_velocity")).element_id)
        self.ball_vel_sensor = np.arange(m.sensor_adr[vel_sensor], m.sensor_adr[vel_sensor] + 3)

        self.frame_body = np.array(
            [bind(mjcf.get_attachment_frame(w.mjcf_model)).element_id for w in walkers]
        )
        self.root_body = np.array([bind(w.root_body).element_id for w in walkers])
        # Humanoids hang from a free joint; the BoxHead slides on x, y, z and steers.
        self.free_root = self.walker_kind == "humanoid"
        if self.free_root:
            roots = [mjcf.get_frame_freejoint(w.mjcf_model) for w in walkers]
        else:
            roots = [w._root_joints[0] for w in walkers]
            self.steer_qpos = np.array(
                [bind(w.mjcf_model.find("joint", "steer")).qposadr for w in walkers]
            ).reshape(-1)
        self.root_qpos = np.array([bind(j).qposadr for j in roots]).reshape(-1)
        self.root_qvel = np.array([bind(j).dofadr for j in roots]).reshape(-1)
        self.walker_qpos = [self._addresses(bind, w, "qposadr", m.jnt_type) for w in walkers]
        self.walker_dof = [self._addresses(bind, w, "dofadr", m.jnt_type) for w in walkers]
        self.joint_qpos = np.stack(
            [np.asarray(bind(w.observable_joints).qposadr).reshape(-1) for w in walkers]
        )
        self.joint_qvel = np.stack(
            [np.asarray(bind(w.observable_joints).dofadr).reshape(-1) for w in walkers]
        )
        self.actuator_ids = np.stack(
            [np.asarray(bind(w.actuators).element_id).reshape(-1) for w in walkers]
        )
        self.num_actuators = self.actuator_ids.shape[1]
        act_adr = m.actuator_actadr[self.actuator_ids]
        self.actuator_act = act_adr if (act_adr >= 0).all() else None
        #: Root-frame axis that points forward (face, egocentric camera): z for the
        #: Y-up CMU humanoid, x for the BoxHead.
        self.forward_axis = 2 if self.walker_kind == "humanoid" else 0
        self.upright_z = float(walkers[0].upright_pose.xpos[2])
        self.upright_quat = np.array(walkers[0].upright_pose.xquat, dtype=float)
        self.upright_quat /= np.linalg.norm(self.upright_quat)

        humanoid = self.walker_kind == "humanoid"
        self.end_effector_body = np.stack(
            [np.asarray(bind(list(w.end_effectors)).element_id).reshape(-1) for w in walkers]
        ) if humanoid else self.root_body[:, None]
        self.head_body = np.array(
            [bind(w.head).element_id for w in walkers]
        ) if humanoid else self.root_body.copy()

        def sensor_adr(sensors) -> np.ndarray:
            ids = np.asarray(bind(list(sensors)).element_id).reshape(-1)
            return np.concatenate(
                [np.arange(m.sensor_adr[i], m.sensor_adr[i] + m.sensor_dim[i]) for i in ids]
            )

        self.sensor_index: list[dict[str, np.ndarray]] = []
        for w in walkers:
            s = w.mjcf_model.sensor
            entry = {
                "sensors_accelerometer": sensor_adr(s.accelerometer),
                "sensors_velocimeter": sensor_adr(s.velocimeter),
                "sensors_gyro": sensor_adr(s.gyro),
                "ball_ego_position": sensor_adr([w.ball_ego_pos_sensor]),
                "ball_ego_linear_velocity": sensor_adr([w.ball_ego_linvel_sensor]),
                "ball_ego_angular_velocity": sensor_adr([w.ball_ego_angvel_sensor]),
            }
            if humanoid:
                entry["end_effectors_pos"] = sensor_adr(w.end_effectors_pos_sensors)
            for key, sensors in w.obs_on_other.items():
                entry[key] = sensor_adr(sensors)
            self.sensor_index.append(entry)

        # geom -> player lookup, for touches and falls.
        self.geom_player = np.full(m.ngeom, -1, dtype=np.int64)
        self.geom_upper_body = np.zeros(m.ngeom, dtype=bool)
        for i, w in enumerate(walkers):
            geoms = w.mjcf_model.find_all("geom")
            ids = np.asarray(bind(geoms).element_id).reshape(-1)
            self.geom_player[ids] = i
            if humanoid:
                lower = set()
                for name in _LOWER_LEG_BODIES:
                    body = w.mjcf_model.find("body", name)
                    lower |= set(np.asarray(bind(body.find_all("geom")).element_id).ravel())
                    lower |= {int(bind(g).element_id) for g in body.geom}
                self.geom_upper_body[[g for g in ids if g not in lower]] = True
            else:
                self.geom_upper_body[ids] = False  # BoxHead rolls on its body

        # Pitch elements moved in place by ``set_pitch``.
        self.wall_body = np.array([bind(b).element_id for b in wall_bodies])
        self.box_body = np.array([bind(b).element_id for b in box_bodies])
        self.box_geom = np.array([bind(b.geom[0]).element_id for b in box_bodies])
        self.goal_body = np.array(
            [bind(mjcf.get_attachment_frame(g.mjcf_model)).element_id
             for g in (arena.home_goal, arena.away_goal)]
        )
        self._goal_build_x = np.array(
            [-constants.BUILD_HALF_SIZE[0] + constants.GOAL_SIZE[0],
             constants.BUILD_HALF_SIZE[0] - constants.GOAL_SIZE[0]]
        )
        self.perimeter_geom = np.asarray(bind(arena._perimeter).element_id).reshape(-1)
        self.hoarding_site = np.asarray(bind(arena._hoarding).element_id).reshape(-1)
        self.light_ids = np.asarray(bind(arena._corner_lights).element_id).reshape(-1)
        self.top_camera = int(bind(arena._top_camera).element_id)

    @staticmethod
    def _addresses(bind, walker, kind: str, jnt_type) -> np.ndarray:
        """All qpos (or dof) addresses of one walker's joints, root joints included."""
        joints = walker.mjcf_model.find_all("joint")
        frame = mjcf.get_frame_freejoint(walker.mjcf_model)
        joints = ([frame] if frame is not None else []) + list(joints)
        widths = {"qposadr": (7, 4, 1, 1), "dofadr": (6, 3, 1, 1)}[kind]
        out = []
        for joint in joints:
            binding = bind(joint)
            start = int(np.ravel(getattr(binding, kind))[0])
            out.append(np.arange(start, start + widths[int(np.ravel(binding.type)[0])]))
        return np.concatenate(out)

    # -------------------------------------------------------------------- pitch
    def set_pitch(self, half_length: float, half_width: float) -> PitchGeometry:
        """Resizes the arena in place to half extents (dm_control ``Pitch.size``).

        Writes the positions dm_control's ``RandomizedPitch.initialize_episode_mjcf``
        would give the hoarding walls, the ball-only field box, the goals, the
        ground, the perimeter and hoarding visuals and the lights, without
        recompiling.
        """
        size = check_pitch_half_size((half_length, half_width), allow_none=False)
        m = self.model
        geometry = PitchGeometry(*size)
        for body, (pos, _) in zip(self.wall_body, dm_pitch._wall_pos_xyaxes(size)):
            m.body_pos[body] = pos
        field_half = (geometry.field_half_length, geometry.field_half_width)
        boxes = dm_pitch._fieldbox_pos_size(field_half, constants.GOAL_SIZE)
        for body, geom, (pos, box) in zip(self.box_body, self.box_geom, boxes):
            m.body_pos[body] = pos
            m.geom_size[geom] = box
            m.geom_aabb[geom] = (0.0, 0.0, 0.0, *box)
            m.geom_rbound[geom] = float(np.linalg.norm(box))
        goal_x = np.array([-size[0] + constants.GOAL_SIZE[0], size[0] - constants.GOAL_SIZE[0]])
        m.body_pos[self.goal_body, 0] = goal_x - self._goal_build_x
        m.geom_size[self.ground_geom, :2] = field_half
        self._resize_visuals(size)
        self.pitch = geometry
        self._slot.owner = self
        self._record_pitch()
        return geometry

    def _record_pitch(self) -> None:
        m = self.model
        self._pitch_patch = {f: (rows, getattr(m, f)[rows].copy())
                             for f, rows in self._pitch_rows.items()}

    @functools.cached_property
    def _pitch_rows(self) -> dict[str, np.ndarray]:
        """The model rows ``set_pitch`` writes, by ``MjModel`` field."""
        geoms = np.concatenate([self.box_geom, [self.ground_geom], self.perimeter_geom])
        return {
            "body_pos": np.concatenate([self.wall_body, self.box_body, self.goal_body]),
            "geom_size": geoms, "geom_aabb": self.box_geom, "geom_rbound": self.box_geom,
            "geom_pos": self.perimeter_geom, "site_pos": self.hoarding_site,
            "site_size": self.hoarding_site, "site_rgba": self.hoarding_site,
            "light_pos": self.light_ids, "light_dir": self.light_ids,
            "cam_fovy": np.array([self.top_camera]),
        }

    def _resize_visuals(self, size: tuple[float, float]) -> None:
        """Perimeter planes, hoarding boxes, lights and top camera (dm_control ``Pitch``)."""
        m = self.model
        depth, _, height = constants.GOAL_SIZE
        k = 0
        for x in (-1, 0, 1):
            for y in (-1, 0, 1):
                if x == 0 and y == 0:
                    continue
                sx = size[0] - 2 * depth if x == 0 else depth
                sy = size[1] - 2 * depth if y == 0 else depth
                m.geom_size[self.perimeter_geom[k]] = (sx, sy, max(size) / 100.0)
                m.geom_pos[self.perimeter_geom[k]] = (x * (size[0] - depth),
                                                      y * (size[1] - depth), 0)
                k += 1
        n = len(self.hoarding_site) // 4
        k = 0
        for dim in (0, 1):
            width, box_height = height / 8, height / 2
            length = size[dim] + (2 * width if dim == 1 else 0.0)
            box = box_height * np.ones(3)
            box[dim], box[1 - dim] = length / n, width
            along = np.linspace(-length, length, n, endpoint=False) + length / n
            for sign in (-1, 1):
                across = sign * (size[1 - dim] + width)
                for a in along:
                    pos = np.array((a, across, width)) if dim == 0 else np.array((across, a, width))
                    angle = np.pi + np.arctan2(pos[0], -abs(pos[1]))
                    hue = (0.5 + angle / (2 * np.pi) - 0.25) % 1
                    site = self.hoarding_site[k]
                    m.site_pos[site], m.site_size[site] = pos, box
                    m.site_rgba[site] = (*colorsys.hsv_to_rgb(hue, 0.7, 1.0), 1.0)
                    k += 1
        field = (size[0] - 2 * depth, size[1] - 2 * depth)
        h = 0.5 * sum(field) * 2 / 3
        for light, (x, y) in zip(
            self.light_ids, [(-field[0], -field[1]), (-field[0], field[1]),
                             (field[0], -field[1]), (field[0], field[1])]
        ):
            m.light_pos[light] = (x, y, h)
            m.light_dir[light] = -np.array((x, y, 2 * h)) / np.linalg.norm((x, y, 2 * h))
        m.cam_fovy[self.top_camera] = (360 / np.pi) * np.arctan2(1.1 * max(size), 95.0)

    # ---------------------------------------------------------------- geometry
    def goal_centres(self) -> np.ndarray:
        """(2, 3) centres of the home and away goal detectors (dm_control ``Goal.mid``)."""
        depth, _, height = constants.GOAL_SIZE
        x = self.pitch.half_length - depth
        return np.array([[-x, 0.0, height], [x, 0.0, height]])

    # --------------------------------------------------------------- placement
    def place_walker(self, i: int, x: float, y: float, yaw: float) -> None:
        """Upright pose (joints at ``qpos0``) at (x, y) with heading ``yaw``, at rest.

        Mirrors dm_control's ``UprightInitializer`` followed by the soccer
        ``UniformInitializer`` (yaw premultiplied onto the upright quaternion).
        """
        d, m = self.data, self.model
        d.qpos[self.walker_qpos[i]] = m.qpos0[self.walker_qpos[i]]
        d.qvel[self.walker_dof[i]] = 0.0
        adr = self.root_qpos[i]
        if self.free_root:
            d.qpos[adr:adr + 3] = (x, y, self.upright_z)
            turn = np.array([np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)])
            quat = np.empty(4)
            mujoco.mju_mulQuat(quat, turn, self.upright_quat)
            d.qpos[adr + 3:adr + 7] = quat
        else:  # BoxHead: root slides hold the position, steer the heading. Its head
            # faces -y at steer 0 (body quat) and steer turns about -z.
            d.qpos[adr:adr + 3] = (x, y, 0.0)
            d.qpos[self.steer_qpos[i]] = -yaw - np.pi / 2
        if self.actuator_act is not None:
            d.act[self.actuator_act[i]] = 0.0

    def walker_yaw(self, i: int) -> float:
        """Heading (rad) that ``place_walker`` gave walker ``i`` (inverse of its yaw)."""
        adr = self.root_qpos[i]
        if not self.free_root:
            return float(-self.data.qpos[self.steer_qpos[i]] - np.pi / 2)
        inverse = np.empty(4)
        mujoco.mju_negQuat(inverse, self.upright_quat)
        turn = np.empty(4)
        mujoco.mju_mulQuat(turn, self.data.qpos[adr + 3:adr + 7], inverse)
        return float(2.0 * np.arctan2(turn[3], turn[0]))

    def place_ball(self, pos, vel=(0.0, 0.0, 0.0)) -> None:
        d = self.data
        d.qpos[self.ball_qpos:self.ball_qpos + 3] = pos
        d.qpos[self.ball_qpos + 3:self.ball_qpos + 7] = (1.0, 0.0, 0.0, 0.0)
        d.qvel[self.ball_qvel:self.ball_qvel + 3] = vel
        d.qvel[self.ball_qvel + 3:self.ball_qvel + 6] = 0.0

    def entities_overlap(self) -> bool:
        """True when the ball or a walker touches another walker or the ball.

        The uniform initializer's rejection test (dm_control
        ``UniformInitializer._has_relevant_contact``); call after ``mj_forward``.
        """
        d = self.data
        if d.ncon == 0:
            return False
        geoms = d.contact.geom[: d.ncon]
        owner = np.where(geoms == self.ball_geom, self.num_players, self.geom_player[geoms])
        return bool(np.any((owner[:, 0] >= 0) & (owner[:, 1] >= 0) & (owner[:, 0] != owner[:, 1])))

    # ---------------------------------------------------------------- physics
    def step_physics(self, after_substep: Callable[[], None] | None = None) -> bool:
        """Simulates one control step (``n_substeps`` physics steps); True if it blew up.

        dm_control's legacy step order (``mj_step2`` then ``mj_step1`` per substep)
        leaves positions, contacts and sensors current at the end. Sensors only
        feed observations, so they are computed on the last substep alone: the
        trajectory is unchanged (the fidelity tests compare it bitwise). A blow-up
        is a MuJoCo instability warning: MuJoCo's checks raise one for a non-finite
        or huge state (and reset it), the last of them in the final ``mj_step1``.
        """
        self.activate()
        m, d = self.model, self.data
        counts = d.warning.number  # a view of the counters, fetched per call (pickling)
        warnings_before = sum(counts[_INSTABILITY_SLICE].tolist())
        opt = m.opt
        flags = opt.disableflags
        opt.disableflags = flags | _SENSORS_OFF
        last = self.n_substeps - 1
        try:
            for k in range(self.n_substeps):
                if k == last:
                    opt.disableflags = flags
                mujoco.mj_step2(m, d)
                mujoco.mj_step1(m, d)
                if after_substep is not None:
                    after_substep()
        finally:
            opt.disableflags = flags
        # MuJoCo's own checks (mj_checkPos / Vel / Acc, the last in the final mj_step1)
        # raise these warnings for a non-finite or huge state, and then reset it
        return sum(counts[_INSTABILITY_SLICE].tolist()) > warnings_before

    def goal_scored(self) -> int:
        """dm_control's goal detectors: +1 when the ball centre is strictly inside the
        away goal box (home scores), -1 inside the home goal box, else 0."""
        depth, half_goal, height = constants.GOAL_SIZE
        half_length = self.pitch.half_length
        x, y, z = self.data.geom_xpos[self.ball_geom].tolist()
        if abs(y) >= half_goal or not 0.0 < z < 2 * height:
            return 0
        if -half_length < x < -half_length + 2 * depth:
            return -1
        if half_length - 2 * depth < x < half_length:
            return 1
        return 0

    def ball_near_goal(self, distance: float) -> bool:
        """Whether the ball centre is within ``distance`` (m, along the pitch) of a goal box."""
        return bool(near_goal(float(self.data.geom_xpos[self.ball_geom, 0]),
                              self.pitch.half_length, distance))

    # ------------------------------------------------------------------ state
    def ball_pos(self) -> np.ndarray:
        """Centre of the ball (the geom; the ball body's origin is at its bottom)."""
        return self.data.geom_xpos[self.ball_geom]

    def ball_vel(self) -> np.ndarray:
        """World linear velocity of the ball centre (dm_control's ``linear_velocity`` sensor)."""
        return self.data.sensordata[self.ball_vel_sensor]

    def player_pos(self) -> np.ndarray:
        return self.data.xpos[self.root_body]

    def player_vel(self) -> np.ndarray:
        """(n, 3) world linear velocity of each walker's root (free joint or slides)."""
        return self.data.qvel[self.root_qvel[:, None] + np.arange(3)]

    def player_quat(self) -> np.ndarray:
        """(n, 4) orientation (w, x, y, z) of each root body, the egocentric frame."""
        return self.data.xquat[self.root_body]
