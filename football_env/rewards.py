"""Football reward channels (appendix "Shaping Rewards", Table "Shaping rewards").

Every channel is computed for all players at once and reported as a flat float info
key per channel, ``infos[agent]["reward_<name>"]`` (``channel_key(name)``; read them
all back with ``channels_in(info)``); the environment reward itself is the game
reward ``scoring + conceding`` (+1 when your team scores, -1 when it concedes).
Flat numeric keys, not a nested dict, so that wrappers which tensorize every info
value (TorchRL's ``PettingZooWrapper``, ``check_env_specs``) accept them.

Definitions follow dm_control's soccer statistics observables where they exist
(``stats_vel_to_ball``, ``stats_closest_vel_to_ball``, ``stats_vel_ball_to_goal``):

* ``scoring``: +1.0 when the player's team scores this step, else 0.
* ``conceding``: -1.0 when the player's team concedes this step, else 0.
* ``velocity_player_to_ball``: the player's horizontal root velocity projected on
  the horizontal unit vector from the player to the ball (m/s).
* ``closest_velocity_to_ball``: ``velocity_player_to_ball`` if the player is its
  team's closest player to the ball, else 0.
* ``velocity_ball_to_goal``: ball velocity projected on the unit vector from the
  ball to the centre of the opponents' goal (m/s).
* ``territory`` (ablation, Section "Ablation Study"): fraction of the field whose
  nearest player belongs to the player's team, on a regular grid.
* ``vel_ball_to_teammate_after_kick`` (ablation): while the player is the last to
  have touched the ball, the ball velocity projected on the unit vector from the
  ball to the player's nearest teammate (m/s); 0 otherwise or without teammates.
* ``match_result``: on the episode's last step +1 / -1 / 0 when the player's team wins /
  loses / draws on the score at that moment, else 0 (paper, "Learning Framework",
  "General Training Setup": +1 / -1 / 0 on the terminal state of the football task;
  the league's payoffs use it).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from football_env.arrays import MatchArrays, stack_rows
from football_env.scene import Scene

CHANNELS = (
    "scoring",
    "conceding",
    "closest_velocity_to_ball",
    "velocity_ball_to_goal",
    "velocity_player_to_ball",
    "territory",
    "vel_ball_to_teammate_after_kick",
    "match_result",
)
#: Prefix of the flat info key of each reward channel: ``info["reward_<name>"]``.
CHANNEL_KEY_PREFIX = "reward_"


def channel_key(name: str) -> str:
    """The info key of reward channel ``name``: ``"reward_" + name``."""
    return CHANNEL_KEY_PREFIX + name


def channels_in(info: Mapping) -> dict[str, float]:
    """Every reward channel of an info dict: its ``reward_*`` keys, prefix stripped, in
    insertion order (``{}`` when it has none)."""
    n = len(CHANNEL_KEY_PREFIX)
    return {k[n:]: v for k, v in info.items()
            if isinstance(k, str) and k.startswith(CHANNEL_KEY_PREFIX)}


#: Info keys of ``CHANNELS``, in order.
CHANNEL_KEYS = tuple(channel_key(c) for c in CHANNELS)
#: Grid resolution (points per axis) of the ``territory`` channel.
TERRITORY_GRID = 16


def _norm(v: np.ndarray) -> np.ndarray:
    """``np.linalg.norm(v, axis=-1, keepdims=True)`` of a float array, without its checks
    (the same operations, so the same bits)."""
    return np.sqrt(np.add.reduce(v * v, axis=-1, keepdims=True))


def _unit(v: np.ndarray) -> np.ndarray:
    return v / (_norm(v) + 1e-7)


def velocity_to_target(pos_xy: np.ndarray, vel_xy: np.ndarray, target_xy: np.ndarray) -> np.ndarray:
    """Velocity (..., 2) projected on the horizontal direction to a target (dm_control)."""
    return np.add.reduce(_unit(target_xy - pos_xy) * vel_xy, axis=-1)


def field_grid(half_length: float, half_width: float, grid: int = TERRITORY_GRID) -> np.ndarray:
    """(grid * grid, 2) regular grid over the field."""
    xs = np.linspace(-half_length, half_length, grid)
    ys = np.linspace(-half_width, half_width, grid)
    return np.stack(np.meshgrid(xs, ys), axis=-1).reshape(-1, 2)


def home_share(grid_x: np.ndarray, grid_y: np.ndarray, x: np.ndarray, y: np.ndarray,
               home: np.ndarray) -> np.ndarray:
    """The ``territory`` channel's home share (...,): the fraction of grid points (columns
    (..., G, 1)) whose closest player (x, y (..., n)) is a ``home`` one (n,) bool."""
    dx = grid_x - x[..., None, :]
    dy = grid_y - y[..., None, :]
    owned = home[(dx * dx + dy * dy).argmin(axis=-1)]
    return owned.sum(axis=-1) / owned.shape[-1]


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Dot products over the last axis, summed in the same order for any batch size (an
    elementwise product, then a sequential 3-term sum), so that a vector env's M matches get
    the bits of M single envs; ``np.einsum`` picks its inner loop by size and did not."""
    return np.add.reduce(a * b, axis=-1)


class RewardChannels:
    """Computes every channel for every player from the current physics state."""

    def __init__(self, scene: Scene):
        self.scene = scene
        n = scene.num_players
        team = scene.player_team
        self._same_team = team[:, None] == team[None, :]
        self._teammate = self._same_team & ~np.eye(n, dtype=bool)
        self._team_sign = np.where(team == 0, 1, -1)
        self._has_teammate = self._teammate.any(axis=1)
        self._any_teammates = bool(self._has_teammate.any())  # not 1 v 1
        self._index = np.arange(n)
        self._home = team == 0
        self._pitch_cache: tuple | None = None  # (pitch, field grid, opponent goal per player)

    def geometry(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The current pitch's territory grid as x and y columns (G, 1) each, and each
        player's target (opponent) goal centre (n, 3)."""
        s = self.scene
        if self._pitch_cache is None or self._pitch_cache[0] is not s.pitch:
            grid = field_grid(s.pitch.field_half_length, s.pitch.field_half_width)
            self._pitch_cache = (s.pitch, (np.ascontiguousarray(grid[:, 0:1]),
                                           np.ascontiguousarray(grid[:, 1:2]),
                                           s.goal_centres()[1 - s.player_team]))
        return self._pitch_cache[1]

    def compute(self, goal: int, last_touch: int,
                final_score: np.ndarray | None = None) -> dict[str, np.ndarray]:
        """Channels as {name: (n,)} for a step whose goal flag is ``goal``.

        Args:
          goal: +1 home scored this step, -1 away scored, 0 no goal.
          last_touch: index of the player who last touched the ball, or -1.
          final_score: (home, away) goals when this step ends the episode, else None.
        """
        final = final_score is not None
        batch = self.compute_batch(
            MatchArrays.of([self.scene.data]), np.array([goal]), np.array([last_touch]),
            np.array([final]), np.asarray(final_score if final else (0, 0))[None],
            [self.geometry()])
        return {k: v[0] for k, v in batch.items()}

    def compute_batch(self, arrays: MatchArrays, goal: np.ndarray, last_touch: np.ndarray,
                      final: np.ndarray, score: np.ndarray,
                      geometry: Sequence[tuple[np.ndarray, np.ndarray, np.ndarray]]
                      ) -> dict[str, np.ndarray]:
        """``compute`` for M replicas of this scene at once: {name: (M, n)}.

        ``goal``, ``last_touch``, ``final`` (the step ends the episode) (M,); ``score``
        (M, 2) (read where final); ``geometry``: each match's ``geometry()``.
        """
        s = self.scene
        grid_x, grid_y, target_goal = (stack_rows([g[i] for g in geometry]) for i in range(3))
        ball = arrays.geom_xpos[:, s.ball_geom]
        ball_vel = arrays.sensordata[:, s.ball_vel_sensor]
        pos = arrays.xpos[:, s.root_body]
        vel = arrays.cvel[:, s.root_body, 3:]
        signed = goal[:, None] * self._team_sign
        to_ball = velocity_to_target(pos[..., :2], vel[..., :2], ball[:, None, :2])
        offset = ball[:, None] - pos
        dist = _dot(offset, offset)
        team_dist = np.where(self._same_team, dist[:, None, :], np.inf)
        closest = np.argmin(team_dist, axis=-1) == self._index
        ball_to_goal = _dot(_unit(target_goal - ball[:, None]), ball_vel[:, None])
        home = home_share(grid_x, grid_y, pos[..., 0], pos[..., 1], self._home)[:, None]
        after_kick = np.zeros(signed.shape)
        kicked = (np.flatnonzero((last_touch >= 0) & self._has_teammate[last_touch])
                  if self._any_teammates else ())
        if len(kicked):  # the ball towards the last toucher's nearest teammate (to the ball)
            kicker = last_touch[kicked]
            mate_dist = np.where(self._teammate[kicker], dist[kicked], np.inf)
            nearest = pos[kicked, np.argmin(mate_dist, axis=-1)]
            after_kick[kicked, kicker] = _dot(_unit(nearest - ball[kicked]), ball_vel[kicked])
        result = (np.where(final[:, None], np.sign(score[:, 0] - score[:, 1]).astype(float)
                           [:, None] * self._team_sign, 0.0) if final.any()
                  else np.zeros(signed.shape))
        scored = goal.any()
        return {
            "scoring": (signed > 0).astype(float) if scored else np.zeros(signed.shape),
            "conceding": np.where(signed < 0, -1.0, 0.0) if scored else np.zeros(signed.shape),
            "closest_velocity_to_ball": np.where(closest, to_ball, 0.0),
            "velocity_ball_to_goal": ball_to_goal,
            "velocity_player_to_ball": to_ball,
            "territory": np.where(self._home, home, 1.0 - home),
            "vel_ball_to_teammate_after_kick": after_kick,
            "match_result": result,
        }
