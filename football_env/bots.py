"""Scripted BoxHead bots: NumPy policies ``bot(observation) -> action`` for one player.

They stand in for the paper's held-out evaluation agents of graded skill (Section
"Experiments", subsection "Multi-Agent Evaluation", and appendix "Evaluators": opponents
that training never optimises against, the weakest acting at random) and play the main
command's default match, on dm_control's BoxHead ball (0.35 m, 45 g). Each reads only the
player's own egocentric observation (``docs/observations.md``): ``ball_ego_position``,
``opponent_goal_mid``, ``team_goal_mid`` and the field corners, which share the BoxHead's
root frame (x forward, y left), and its gyro and velocimeter.

Actions are dm_control's BoxHead ``(roll, steer, kick)`` in [-1, 1]: a negative roll drives
forward (gear -30), a positive steer turns clockwise (steer axis -z), a positive kick
extends the leg (the BoxHead jumps).

* ``chaser``: drives at the ball and through it, whatever the direction.
* ``chaser_shooter``: gets behind the ball as seen from the opponent goal (going round it
  when on the wrong side) and drives it towards the goal.
* ``defender``: holds a point on the segment from its own goal to the ball and clears the
  ball towards the opponent goal when it comes close.

Every bot gets unstuck (:class:`Bot`): when it has been driving or turning without moving
for ``STUCK_SECONDS`` (pressed against another player, or pinning the ball against a line
or in a corner), or has stood beside a ball nobody moves for ``IDLE_BALL_SECONDS``, it backs
off turning to one side and kicking (the leg's push frees a bot wedged against a player at
the hoardings, where reversing alone does not), drives off sideways, ``ESCAPE_SECONDS`` in
all, then comes at the ball again from the new angle. The side is drawn from the bot's own
seeded generator, so two mirrored bots locked together part, and a bot is deterministic
given its seed.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from football_env.constants import CONTROL_TIMESTEP

Observation = Mapping[str, Any]

#: Distance (m) behind the ball (away from the target) the shooter lines up at.
BEHIND = 1.2
#: Lateral offset (m) of the way round the ball when on the wrong side of it.
AROUND = 1.5
#: Distance (m) to the ball within which the defender leaves its post to clear.
CLEAR_RADIUS = 2.5

#: PD gains of the steering (per rad of heading error, per rad/s of yaw rate).
STEER_GAIN, STEER_DAMPING = 1.5, 0.5

#: Ball distance (m) within which a bot that does not move counts as blocked (the wheel and
#: the ball, 0.35 m each, touch at 0.7 m).
BLOCKED_DISTANCE = 0.9
#: How far (m) beyond the field lines the bots' aim points may lie (the hoardings stand
#: 1.2 m beyond them; the BoxHead's wheel is 0.35 m wide).
FIELD_MARGIN = 0.7
#: Distance (m) to a target below which the bots slow down (they roll at up to ~5 m/s;
#: 3.0 before issue 29: the shooter then scored 8 goals in 10 45-s matches against random,
#: 15 with 1.5).
APPROACH = 1.5

#: Forward speed (m/s) and yaw rate (rad/s) below which a bot counts as not moving.
STUCK_SPEED = 0.3
#: Seconds of driving or turning without moving after which a bot changes its approach.
STUCK_SECONDS = 1.0
#: Seconds beside a still ball (within ``IDLE_BALL_DISTANCE`` m, both still) after which a
#: bot changes its approach.
IDLE_BALL_SECONDS = 2.0
IDLE_BALL_DISTANCE = 2.5
#: Length (s) of the manoeuvre: the first ``BACK_OFF_SHARE`` of it reversing while turning
#: and kicking, the rest driving off at right angles to the ball's direction.
ESCAPE_SECONDS = 1.2
BACK_OFF_SHARE = 0.4

_KEYS = ("ball_ego_position", "opponent_goal_mid", "team_goal_mid")


def _xy(observation: Observation, key: str) -> np.ndarray:
    return np.asarray(observation[key], float).ravel()[:2]


def _unit(v: np.ndarray) -> np.ndarray:
    n = float(np.hypot(*v))
    return v / n if n > 1e-9 else np.array([1.0, 0.0])


def _steer(angle: float, yaw_rate: float) -> float:
    """PD steering towards a heading ``angle`` (rad, counter-clockwise) given the yaw rate."""
    return -float(np.clip(STEER_GAIN * angle - STEER_DAMPING * yaw_rate, -1.0, 1.0))


def drive_to(target: np.ndarray, yaw_rate: float = 0.0, face: np.ndarray | None = None,
             stop_radius: float = 0.0) -> np.ndarray:
    """Roll and steer towards an egocentric ``target`` (x forward, y left); within
    ``stop_radius`` stand and turn towards ``face`` instead. Returns (roll, steer, kick=-1)."""
    distance = float(np.hypot(*target))
    if distance < stop_radius:
        aim = face if face is not None else target
        return np.array([0.0, _steer(float(np.arctan2(aim[1], aim[0])), yaw_rate), -1.0])
    angle = float(np.arctan2(target[1], target[0]))
    # full speed when facing the target; slow down for sharp turns and close to it
    speed = np.clip(np.cos(angle), 0.0, 1.0) ** 2 * np.clip(distance / APPROACH, 0.25, 1.0)
    return np.array([-speed, _steer(angle, yaw_rate), -1.0])


@dataclass(frozen=True)
class View:
    """What the bots read from one observation (egocentric, x forward, y left)."""

    ball: np.ndarray
    goal: np.ndarray  # opponent goal centre
    own: np.ndarray  # own goal centre
    yaw_rate: float  # rad/s, counter-clockwise
    speed: float  # m/s, forward
    ball_speed: float = 0.0  # m/s, the ball relative to the player (horizontal)
    field: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None = None
    """(centre, unit towards the opponent goal, unit to its left, half extents) of the
    field, from the field-corner observations; None without them."""

    def inside(self, point: np.ndarray, margin: float = FIELD_MARGIN) -> np.ndarray:
        """``point`` moved into the field grown by ``margin`` (players may cross the lines
        up to the hoardings; the ball may not)."""
        if self.field is None:
            return point
        centre, ex, ey, half = self.field
        local = np.array([(point - centre) @ ex, (point - centre) @ ey])
        local = np.clip(local, -(half + margin), half + margin)
        return centre + local[0] * ex + local[1] * ey

    @classmethod
    def of(cls, observation: Observation) -> View:
        gyro = np.asarray(observation.get("sensors_gyro", np.zeros(3)), float).ravel()
        up = np.asarray(observation.get("world_zaxis", (0.0, 0.0, 1.0)), float).ravel()
        velocity = np.asarray(observation.get("sensors_velocimeter", np.zeros(3)), float)
        goal, own = _xy(observation, "opponent_goal_mid"), _xy(observation, "team_goal_mid")
        field = None
        if "field_front_left" in observation and "field_back_right" in observation:
            far_left = _xy(observation, "field_front_left")
            near_right = _xy(observation, "field_back_right")
            ex = _unit(goal - own)
            ey = np.array([-ex[1], ex[0]])
            diagonal = far_left - near_right
            field = (0.5 * (far_left + near_right), ex, ey,
                     0.5 * np.abs([diagonal @ ex, diagonal @ ey]))
        ball_velocity = observation.get("ball_ego_linear_velocity", np.zeros(3))
        return cls(_xy(observation, "ball_ego_position"), goal, own, float(gyro @ up),
                   float(velocity.ravel()[0]), float(np.hypot(*np.ravel(ball_velocity)[:2])),
                   field)


def shoot_at(view: View, goal: np.ndarray) -> np.ndarray:
    """Line up behind the ball as seen from ``goal`` (egocentric) and drive it there.

    The aim point slides from ``BEHIND`` m behind the ball onto the ball as the player comes
    into line with the ball and the goal; from in front of the ball it goes round it.
    """
    ball = view.ball
    u = _unit(goal - ball)  # ball -> goal
    n = np.array([-u[1], u[0]])
    me = -ball  # the player relative to the ball
    along, across = float(me @ u), float(me @ n)
    distance = float(np.hypot(*ball))
    alignment = float(_unit(ball) @ u)  # 1 when the ball lies straight between me and goal
    if along > -0.3:  # beside or in front of the ball: go round it, on my side
        side = 1.0 if across >= 0 else -1.0
        return drive_to(view.inside(ball - BEHIND * u + side * AROUND * n), view.yaw_rate)
    if distance < BLOCKED_DISTANCE and view.speed < 0.3:
        # pressed against the ball but not moving (an opponent pushes back): slip round it
        side = 1.0 if across >= 0 else -1.0
        return drive_to(ball + side * AROUND * n + 0.3 * u, view.yaw_rate)
    if alignment > 0.95 and abs(across) < 0.25 + 0.2 * distance:
        # in line: drive through the ball towards the goal at full speed
        action = drive_to(ball + 0.5 * u, view.yaw_rate)
        action[0] = -1.0 if abs(np.arctan2(ball[1], ball[0])) < 0.3 else 0.0
        return action
    back = BEHIND * float(np.clip((1.0 - alignment) * 10.0, 0.3, 1.0))
    target = view.inside(ball - back * u)
    if float(np.hypot(*target)) < 0.5:  # as far behind as the field allows: push it
        return drive_to(ball, view.yaw_rate)
    return drive_to(target, view.yaw_rate)


def chaser(view: View) -> np.ndarray:
    """Drive at the ball and through it."""
    action = drive_to(view.ball + 0.5 * _unit(view.ball), view.yaw_rate)
    action[0] = min(action[0], -0.3)
    return action


def chaser_shooter(view: View) -> np.ndarray:
    """Get behind the ball relative to the opponent goal and drive it into the goal."""
    return shoot_at(view, view.goal)


def defender(view: View) -> np.ndarray:
    """Hold a post between the ball and the own goal; clear the ball when it comes close."""
    to_ball = view.ball - view.own
    reach = float(np.hypot(*to_ball))
    me_from_goal = float(np.hypot(*view.own))  # the player is at the origin
    if float(np.hypot(*view.ball)) < CLEAR_RADIUS and me_from_goal < reach + 0.5:
        # goal-side of a nearby ball: clear it towards the opponent goal
        return shoot_at(view, view.goal)
    post = view.inside(view.own + _unit(to_ball) * float(np.clip(0.35 * reach, 1.5, 6.0)))
    return drive_to(post, view.yaw_rate, face=view.ball, stop_radius=0.4)


BOTS: dict[str, Callable[[View], np.ndarray]] = {
    "chaser": chaser,
    "chaser_shooter": chaser_shooter,
    "defender": defender,
}


def _steps(seconds: float) -> int:
    return max(1, int(round(seconds / CONTROL_TIMESTEP)))  # bots count control steps


class Bot:
    """One scripted player: ``bot(observation) -> action`` (float32, the BoxHead's 3 actions),
    one call per control step; it gets unstuck as the module docs say (``seed`` draws the
    side it turns to)."""

    def __init__(self, name: str, fn: Callable[[View], np.ndarray], seed: int | None = 0):
        self.name = name
        self._fn = fn
        self._seed = 0 if seed is None else int(seed)
        self.reset()

    def __call__(self, observation: Observation) -> np.ndarray:
        if not isinstance(observation, Mapping):
            raise TypeError(f"bot {self.name!r} needs Dict observations (egocentric keys "
                            f"{_KEYS}); build the env with flatten_observations=False")
        missing = [k for k in _KEYS if k not in observation]
        if missing:
            raise KeyError(f"bot {self.name!r} needs observation keys {missing}")
        view = View.of(observation)
        action = self._escape(view) if self._escaping else self._fn(view)
        if not self._escaping:
            self._watch(view, action)
        return np.clip(action, -1.0, 1.0).astype(np.float32)

    @property
    def escapes(self) -> int:
        """How many times this episode the bot changed its approach."""
        return self._escapes

    @property
    def _escaping(self) -> bool:
        return self._escape_left > 0

    def _watch(self, view: View, action: np.ndarray) -> None:
        """Counts the steps driving without moving and beside an idle ball; starts the
        manoeuvre when either lasts too long."""
        still = abs(view.speed) < STUCK_SPEED
        commanding = abs(float(action[0])) > 0.3 or abs(float(action[1])) > 0.3
        blocked = still and abs(view.yaw_rate) < STUCK_SPEED and commanding
        self._stuck = self._stuck + 1 if blocked else 0
        near = float(np.hypot(*view.ball)) < IDLE_BALL_DISTANCE
        self._idle = self._idle + 1 if still and near and view.ball_speed < STUCK_SPEED else 0
        if self._stuck >= _steps(STUCK_SECONDS) or self._idle >= _steps(IDLE_BALL_SECONDS):
            self._stuck = self._idle = 0
            self._escape_left = _steps(ESCAPE_SECONDS)
            self._side = float(self._rng.choice((-1.0, 1.0)))
            self._escapes += 1

    def _escape(self, view: View) -> np.ndarray:
        """Back off turning towards ``_side`` and kicking, then drive off at right angles to
        the ball."""
        self._escape_left -= 1
        if self._escape_left >= _steps(ESCAPE_SECONDS * (1.0 - BACK_OFF_SHARE)):
            return np.array([0.8, -0.8 * self._side, 1.0])  # reverse, turning, kicking
        away = _unit(view.ball)
        sideways = self._side * np.array([-away[1], away[0]])
        return drive_to(2.0 * sideways, view.yaw_rate)

    def reset(self) -> None:
        """A new episode: the manoeuvre state and the side generator start again."""
        self._rng = np.random.default_rng(self._seed)
        self._stuck = self._idle = self._escape_left = self._escapes = 0
        self._side = 1.0

    def __repr__(self) -> str:
        return f"Bot({self.name!r})"


def make_bot(name: str, action_space: Any = None, seed: int | None = None) -> Bot:
    """The scripted bot ``name`` (one of ``BOTS``); ``action_space`` is checked to be the
    BoxHead's (shape (3,)) when given; ``seed`` (None: 0) seeds the side it turns to when
    it gets unstuck."""
    if name not in BOTS:
        raise ValueError(f"unknown bot {name!r}; bots are {sorted(BOTS)}")
    shape = getattr(action_space, "shape", None)
    if action_space is not None and tuple(shape or ()) != (3,):
        raise ValueError(f"bot {name!r} plays the BoxHead walker (3 actions: roll, steer, "
                         f"kick), got an action space of shape {shape}; use walker='boxhead'")
    return Bot(name, BOTS[name], seed)
