"""Football scenarios: the probe task (paper Section 5 "Probe Task", appendix "Probe Tasks").

The probe task is a 5 s 2v2 game from a kick-off "designed such that kicking the ball
towards a teammate should be a beneficial strategy": the passer (``home_0``) starts deep
in its own half with the ball close by, the receiver (``home_1``) near the centre line
on a wing chosen with equal probability, the defenders (``away_0``, ``away_1``) near the
centre. Each is placed uniformly in a small region (``ProbeRegions``, metres, home
attacks +x) on a fixed pitch (``PROBE_PITCH_HALF_SIZE``)::

    import football_env
    from football_env import scenarios
    env = football_env.parallel_env(scenario="probe")
    # equivalently: parallel_env(**scenarios.probe_env_kwargs())

``probe_score`` (pure NumPy, no simulation) scores one episode from its recorded
touches and ball velocities.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from football_env import constants
from football_env.scene import half_size_from_area

if TYPE_CHECKING:
    from football_env.game import FootballGame

#: Probe episode length (s): "a short football game, lasting 5 seconds".
PROBE_TIME_LIMIT = 5.0
#: Fixed arena half extents (m) of the probe: the 2v2 pitch of median area (225 m^2 per
#: player, the middle of the paper's range): field 32.2 m x 23.5 m.
PROBE_PITCH_HALF_SIZE: tuple[float, float] = half_size_from_area(
    4 * 0.5 * (constants.MIN_AREA_PER_PLAYER + constants.MAX_AREA_PER_PLAYER)
)

Box = tuple[tuple[float, float], tuple[float, float]]  # ((x_min, x_max), (y_min, y_max))


@dataclass(frozen=True)
class ProbeRegions:
    """Where each role starts (metres, pitch centre at the origin, home attacks +x).

    Attributes:
      passer: box of the passer's root, deep in its own half.
      passer_yaw: half-range (rad) of the passer's heading around +x (facing the opponents).
      ball_distance: (min, max) metres from the passer to the ball.
      ball_bearing: half-range (rad) of the ball's bearing around the passer's heading.
      receiver_x: x range of the receiver, near the centre line.
      receiver_abs_y: |y| range of the receiver; the sign (wing) is +-1 with probability 1/2.
      defenders: one box per defender, near the centre.
      others_yaw: half-range (rad) of the other players' headings, around +x for the
        receiver and -x (facing the attackers) for the defenders.
    """

    passer: Box = ((-11.0, -8.0), (-2.0, 2.0))
    passer_yaw: float = np.pi / 6
    ball_distance: tuple[float, float] = (0.8, 1.5)
    ball_bearing: float = np.pi / 6
    receiver_x: tuple[float, float] = (-2.0, 1.0)
    receiver_abs_y: tuple[float, float] = (6.0, 9.0)
    defenders: tuple[Box, Box] = (((1.0, 4.0), (-3.0, -0.5)), ((1.0, 4.0), (0.5, 3.0)))
    others_yaw: float = np.pi / 6


def _uniform(rng: np.random.Generator, box: Box) -> tuple[float, float]:
    (x0, x1), (y0, y1) = box
    return float(rng.uniform(x0, x1)), float(rng.uniform(y0, y1))


class ProbeSpawner:
    """A ``FootballGame`` spawner for the probe kick-off (picklable, so envs using it are).

    It needs two players per team and puts the arena at ``pitch_half_size`` (in place)
    whatever size the game sampled, so the probe's geometry is fixed.
    """

    def __init__(self, regions: ProbeRegions = ProbeRegions(),
                 pitch_half_size: tuple[float, float] = PROBE_PITCH_HALF_SIZE):
        self.regions = regions
        self.pitch_half_size = tuple(float(v) for v in pitch_half_size)

    def __call__(self, game: FootballGame, rng: np.random.Generator) -> None:
        import mujoco

        scene = game.scene
        if scene.num_home != 2 or scene.num_away != 2:
            raise ValueError(f"the probe task is 2v2, got {scene.num_home}v{scene.num_away}")
        if (scene.pitch.half_length, scene.pitch.half_width) != self.pitch_half_size:
            scene.set_pitch(*self.pitch_half_size)
        r = self.regions
        for _ in range(constants.MAX_SPAWN_RETRIES + 1):
            x, y = _uniform(rng, r.passer)
            yaw = rng.uniform(-r.passer_yaw, r.passer_yaw)
            scene.place_walker(0, x, y, yaw)
            bearing = yaw + rng.uniform(-r.ball_bearing, r.ball_bearing)
            distance = rng.uniform(*r.ball_distance)
            scene.place_ball((x + distance * np.cos(bearing), y + distance * np.sin(bearing), 0.0))
            side = 1.0 if rng.random() < 0.5 else -1.0
            scene.place_walker(1, rng.uniform(*r.receiver_x), side * rng.uniform(*r.receiver_abs_y),
                               rng.uniform(-r.others_yaw, r.others_yaw))
            for k, box in enumerate(r.defenders):
                scene.place_walker(2 + k, *_uniform(rng, box),
                                   np.pi + rng.uniform(-r.others_yaw, r.others_yaw))
            mujoco.mj_forward(scene.model, scene.data)
            if not scene.entities_overlap():
                return
        raise RuntimeError("probe_spawn: no overlap-free kick-off")

    def __repr__(self) -> str:
        return f"ProbeSpawner({self.regions!r}, pitch_half_size={self.pitch_half_size})"


#: The probe kick-off with the default regions and pitch.
probe_spawn = ProbeSpawner()


def probe_env_kwargs() -> dict[str, Any]:
    """Keywords of ``football_env.parallel_env`` for the probe task."""
    return {"team_size": 2, "time_limit": PROBE_TIME_LIMIT,
            "pitch_half_size": PROBE_PITCH_HALF_SIZE, "spawner": probe_spawn}


# ----------------------------------------------------------------------- probe score
@dataclass(frozen=True)
class ProbeOutcome:
    """The probe result of one episode.

    Attributes:
      score: 1 (passer's first touch sends the ball forwards to the receiver's wing),
        0 (forwards to the other wing) or 0.5 (``reason`` says why it is neutral).
      step: row of the passer's first touch, or -1.
      reason: "towards_receiver", "away_from_receiver", "defender_first", "backwards",
        "straight" (no sideways velocity) or "no_touch".
    """

    score: float
    step: int
    reason: str


def probe_outcome(touch: np.ndarray, ball_vel: np.ndarray, receiver_y0: float, *,
                  passer: int = 0, defenders: Iterable[int] = (2, 3),
                  attack_sign: float = 1.0) -> ProbeOutcome:
    """Scores one probe episode (appendix "Probe Tasks").

    ``1/2 + 1/2 sign(ball_vel_y(s_tau)) sign(receiver_y(s_0))`` where ``tau`` is the
    passer's first touch; 0.5 if a defender touches the ball first (at or before ``tau``),
    if that touch sends the ball backwards (``attack_sign * ball_vel_x <= 0``), or if the
    passer never touches it. The receiver's own touches are ignored.

    Args:
      touch: (T, n) bool, whether each player touched the ball during step t (as
        ``match_state()["touch"]`` per step or a ``Recording.touch``).
      ball_vel: (T, 3) ball velocity at the end of step t (m/s).
      receiver_y0: the receiver's y at the kick-off (``player_pos[receiver, 1]`` at reset).
      passer: player index of the passer. defenders: indices of the defenders.
      attack_sign: +1 when the passer's team attacks +x (home), -1 otherwise.
    """
    touch = np.asarray(touch, dtype=bool)
    ball_vel = np.asarray(ball_vel, dtype=float)
    if touch.ndim != 2 or ball_vel.shape != (len(touch), 3):
        raise ValueError(f"touch must be (T, n) and ball_vel (T, 3), got {touch.shape} and "
                         f"{ball_vel.shape}")
    steps = np.flatnonzero(touch[:, passer])
    if steps.size == 0:
        return ProbeOutcome(0.5, -1, "no_touch")
    tau = int(steps[0])
    if touch[: tau + 1, list(defenders)].any():
        return ProbeOutcome(0.5, tau, "defender_first")
    vx, vy = ball_vel[tau, 0], ball_vel[tau, 1]
    if attack_sign * vx <= 0:
        return ProbeOutcome(0.5, tau, "backwards")
    product = float(np.sign(vy) * np.sign(receiver_y0))
    reason = {1.0: "towards_receiver", -1.0: "away_from_receiver"}.get(product, "straight")
    return ProbeOutcome(0.5 + 0.5 * product, tau, reason)


def probe_score(touch: np.ndarray, ball_vel: np.ndarray, receiver_y0: float,
                **kwargs: Any) -> float:
    """The probe score of one episode (see ``probe_outcome``)."""
    return probe_outcome(touch, ball_vel, receiver_y0, **kwargs).score


def probe_score_of_states(states: list[dict[str, Any]], passer: int = 0,
                          receiver: int = 1) -> float:
    """Probe score from ``env.match_state()`` taken after reset and after every step.

    The probe is 2v2 with home attacking +x: defenders are players 2 and 3.
    """
    if len(states) < 1:
        raise ValueError("need at least the state after reset")
    touch = np.stack([s["touch"] for s in states])
    ball_vel = np.stack([s["ball_vel"] for s in states])
    return probe_score(touch, ball_vel, float(states[0]["player_pos"][receiver, 1]),
                       passer=passer, defenders=(2, 3))


# ------------------------------------------------------------------------- registry
#: Named scenarios: keyword defaults of ``football_env.parallel_env``.
SCENARIOS: dict[str, Callable[[], dict[str, Any]]] = {
    "football": dict,
    "probe": probe_env_kwargs,
}


def with_scenario(scenario: str, kwargs: dict[str, Any]) -> dict[str, Any]:
    """``kwargs`` over the scenario's defaults (explicit keywords win)."""
    if scenario not in SCENARIOS:
        raise ValueError(f"scenario must be one of {sorted(SCENARIOS)}, got {scenario!r}")
    return {**SCENARIOS[scenario](), **kwargs}
