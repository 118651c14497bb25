"""Scripted BoxHead bots: NumPy policies ``bot(observation) -> action`` for one player.

They are the graded, held-out evaluators of the paper's protocol below the learned agents
(Section 3.4 "Evaluation": evaluators never optimised against) and the players of the main
command's default match. Each reads only the player's own egocentric observation
(``docs/observations.md``): ``ball_ego_position``, ``opponent_goal_mid`` and
``team_goal_mid``, which share the BoxHead's root frame (x forward, y left).

Actions are dm_control's BoxHead ``(roll, steer, kick)`` in [-1, 1]: a negative roll drives
forward (gear -30), a positive steer turns clockwise (steer axis -z), a positive kick
extends the leg (the BoxHead jumps).

* ``chaser``: drives at the ball and through it, whatever the direction.
* ``chaser_shooter``: gets behind the ball as seen from the opponent goal (going round it
  when on the wrong side) and drives it towards the goal.
* ``defender``: holds a point on the segment from its own goal to the ball and clears the
  ball towards the opponent goal when it comes close.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

Observation = Mapping[str, Any]

#: Distance (m) behind the ball (away from the target) the shooter lines up at.
BEHIND = 1.2
#: Lateral offset (m) of the way round the ball when on the wrong side of it.
AROUND = 1.5
#: Distance (m) to the ball within which the defender leaves its post to clear.
CLEAR_RADIUS = 2.5

#: PD gains of the steering (per rad of heading error, per rad/s of yaw rate).
STEER_GAIN, STEER_DAMPING = 1.5, 0.5

#: Distance (m) to a target below which the bots slow down (they roll at up to ~5 m/s).
APPROACH = 3.0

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

    @classmethod
    def of(cls, observation: Observation) -> View:
        gyro = np.asarray(observation.get("sensors_gyro", np.zeros(3)), float).ravel()
        up = np.asarray(observation.get("world_zaxis", (0.0, 0.0, 1.0)), float).ravel()
        velocity = np.asarray(observation.get("sensors_velocimeter", np.zeros(3)), float)
        return cls(_xy(observation, "ball_ego_position"), _xy(observation, "opponent_goal_mid"),
                   _xy(observation, "team_goal_mid"), float(gyro @ up),
                   float(velocity.ravel()[0]))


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
        return drive_to(ball - BEHIND * u + side * AROUND * n, view.yaw_rate)
    if alignment > 0.95 and abs(across) < 0.25 + 0.2 * distance:
        # in line: drive through the ball towards the goal at full speed
        action = drive_to(ball + 0.5 * u, view.yaw_rate)
        action[0] = -1.0 if abs(np.arctan2(ball[1], ball[0])) < 0.3 else 0.0
        return action
    back = BEHIND * float(np.clip((1.0 - alignment) * 10.0, 0.3, 1.0))
    return drive_to(ball - back * u, view.yaw_rate)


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
    post = view.own + _unit(to_ball) * float(np.clip(0.35 * reach, 1.5, 6.0))
    return drive_to(post, view.yaw_rate, face=view.ball, stop_radius=0.4)


BOTS: dict[str, Callable[[View], np.ndarray]] = {
    "chaser": chaser,
    "chaser_shooter": chaser_shooter,
    "defender": defender,
}


class Bot:
    """One scripted player: ``bot(observation) -> action`` (float32, the BoxHead's 3 actions)."""

    def __init__(self, name: str, fn: Callable[[View], np.ndarray]):
        self.name = name
        self._fn = fn

    def __call__(self, observation: Observation) -> np.ndarray:
        if not isinstance(observation, Mapping):
            raise TypeError(f"bot {self.name!r} needs Dict observations (egocentric keys "
                            f"{_KEYS}); build the env with flatten_observations=False")
        missing = [k for k in _KEYS if k not in observation]
        if missing:
            raise KeyError(f"bot {self.name!r} needs observation keys {missing}")
        return np.clip(self._fn(View.of(observation)), -1.0, 1.0).astype(np.float32)

    def reset(self) -> None:
        """Bots are stateless (kept for the policy interface)."""

    def __repr__(self) -> str:
        return f"Bot({self.name!r})"


def make_bot(name: str, action_space: Any = None) -> Bot:
    """The scripted bot ``name`` (one of ``BOTS``); ``action_space`` is checked to be the
    BoxHead's (shape (3,)) when given."""
    if name not in BOTS:
        raise ValueError(f"unknown bot {name!r}; bots are {sorted(BOTS)}")
    shape = getattr(action_space, "shape", None)
    if action_space is not None and tuple(shape or ()) != (3,):
        raise ValueError(f"bot {name!r} plays the BoxHead walker (3 actions: roll, steer, "
                         f"kick), got an action space of shape {shape}; use walker='boxhead'")
    return Bot(name, BOTS[name])
