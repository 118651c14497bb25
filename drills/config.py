"""Drill configuration: one frozen dataclass per drill, every knob a constructor keyword.

``gym.make("HumanoidFollow-v0", target_speed=(1.0, 2.0))`` overrides one field of
``FollowConfig``; an unknown keyword raises Python's own ``TypeError`` wording
(``FollowEnv.__init__() got an unexpected keyword argument 'frameskip'``), on which
keyword probing such as TorchRL's ``GymEnv`` relies. The shared fields are validated with
``football_env.validation``, as the football env's keywords are. The paper (Section 3.3, Table
"Training drills") leaves episode lengths, speeds and ranges open; the defaults chosen
here, and why, are in ``docs/drills.md``.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, TypeVar

from football_env import constants, validation
from football_env.scene import half_size_from_area
from football_env.walkers import WALKER_KINDS

#: Default arena half extents (m) of every drill: the football pitch of median area,
#: 225 m^2 per player for four players (the middle of the paper's [100, 350] m^2 range).
DEFAULT_PITCH_HALF_SIZE: tuple[float, float] = half_size_from_area(
    4 * 0.5 * (constants.MIN_AREA_PER_PLAYER + constants.MAX_AREA_PER_PLAYER)
)


def _check_range(name: str, value: tuple[float, float], low: float = 0.0) -> None:
    if len(value) != 2 or not low <= value[0] <= value[1]:
        raise ValueError(f"{name} must be a (min, max) pair with {low} <= min <= max, "
                         f"got {value!r}")


@dataclass(frozen=True)
class DrillConfig:
    """Fields shared by every drill.

    Attributes:
      time_limit: episode length in seconds (truncation).
      pitch_half_size: fixed arena half extents (length, width) in metres, or ``None`` to
        sample one per episode as football does (area per player uniform in [100, 350] m^2
        for four players, dm_control's 4:3 aspect ratio).
      field_margin: metres kept between sampled targets/ball and the touch and goal lines.
      walker, walker_version: as ``football_env.FootballParallelEnv``.
      physics_timestep, control_timestep: seconds (control a multiple of physics).
      shaping_weights: {channel: weight} added to the paper's environment reward, e.g.
        ``{"velocity_player_to_ball": 0.1}``; empty (default) gives the paper's reward.
      render_width, render_height: frame size (pixels) for ``render_mode="rgb_array"``.
    """

    time_limit: float = 10.0
    pitch_half_size: tuple[float, float] | None = DEFAULT_PITCH_HALF_SIZE
    field_margin: float = 1.0
    walker: str = "humanoid"
    walker_version: str = "2019"
    physics_timestep: float = constants.PHYSICS_TIMESTEP
    control_timestep: float = constants.CONTROL_TIMESTEP
    shaping_weights: Mapping[str, float] = field(default_factory=dict)
    render_width: int = 640
    render_height: int = 480

    def validate(self) -> None:
        """Raises ``ValueError`` / ``TypeError`` naming the first bad field and its range."""
        _, control = validation.check_timesteps(self.physics_timestep, self.control_timestep)
        validation.check_time_limit(self.time_limit, control)
        validation.check_number("field_margin", self.field_margin, "metres", strict=False)
        validation.check_pitch_half_size(self.pitch_half_size)
        validation.check_choice("walker", self.walker, WALKER_KINDS)
        validation.check_choice("walker_version", self.walker_version, ("2019", "2020"))
        validation.check_int("render_width", self.render_width, 1, validation.MAX_RENDER_SIZE)
        validation.check_int("render_height", self.render_height, 1,
                             validation.MAX_RENDER_SIZE)
        if not isinstance(self.shaping_weights, Mapping):
            raise TypeError(f"shaping_weights must be a mapping {{channel: weight}}, "
                            f"got {self.shaping_weights!r}")


C = TypeVar("C", bound=DrillConfig)


def make_config(default: C, overrides: Mapping[str, Any], owner: str = "__init__") -> C:
    """``default`` with ``overrides`` applied, validated. An unknown field raises
    ``TypeError`` in Python's wording for ``owner`` (``"DribbleEnv.__init__"``)."""
    names = {f.name for f in dataclasses.fields(default)}
    unknown = [k for k in overrides if k not in names]
    if unknown:
        raise TypeError(f"{owner}() got an unexpected keyword argument {unknown[0]!r} "
                        f"(keywords: render_mode and the fields of {type(default).__name__}: "
                        f"{', '.join(sorted(names))})")
    config = dataclasses.replace(default, **overrides)
    config.validate()
    return config


@dataclass(frozen=True)
class MovingTargetConfig(DrillConfig):
    """Follow / dribble: a target on the ground moving at a fixed velocity.

    Attributes:
      target_speed: (min, max) m/s; the speed is uniform in it, the heading uniform.
      future_steps: control steps ahead at which the target's future positions are observed.
      start_distance: (min, max) metres between the player and the target's start
        (dribble: between the player and the ball, which starts on the target).
    """

    time_limit: float = 8.0
    target_speed: tuple[float, float] = (0.5, 2.0)
    future_steps: tuple[int, ...] = (10, 20, 30, 40, 50)
    start_distance: tuple[float, float] = (0.0, 1.0)

    def validate(self) -> None:
        super().validate()
        _check_range("target_speed", self.target_speed)
        _check_range("start_distance", self.start_distance)
        if not self.future_steps or any(int(k) < 1 for k in self.future_steps):
            raise ValueError(f"future_steps must be positive step counts, "
                             f"got {self.future_steps!r}")


@dataclass(frozen=True)
class FollowConfig(MovingTargetConfig):
    """Defaults of ``HumanoidFollow-v0`` (see ``MovingTargetConfig``)."""


@dataclass(frozen=True)
class DribbleConfig(MovingTargetConfig):
    """Defaults of ``HumanoidDribble-v0``: slower target, longer episode."""

    time_limit: float = 10.0
    target_speed: tuple[float, float] = (0.25, 1.25)
    start_distance: tuple[float, float] = (0.6, 1.5)


@dataclass(frozen=True)
class ShootConfig(DrillConfig):
    """Defaults of ``HumanoidShoot-v0``.

    Attributes:
      touch_budget: control steps with a ball contact allowed (paper: three); the next
        contact ends the episode (terminated, no goal).
      start_distance: (min, max) metres between the player and the ball.
      settle_speed: once the budget is spent, the episode ends (terminated) when the ball
        is slower than this (m/s): it can no longer reach the goal.
    """

    time_limit: float = 10.0
    touch_budget: int = 3
    start_distance: tuple[float, float] = (1.0, 4.0)
    settle_speed: float = 0.05

    def validate(self) -> None:
        super().validate()
        if not isinstance(self.touch_budget, int) or self.touch_budget < 1:
            raise ValueError(f"touch_budget must be a positive integer, got {self.touch_budget!r}")
        _check_range("start_distance", self.start_distance)


@dataclass(frozen=True)
class KickToTargetConfig(DrillConfig):
    """Defaults of ``HumanoidKickToTarget-v0``.

    Attributes:
      window: (min, max) seconds of the window in which the ball may be touched (paper: 2-6).
      settle_time: seconds after the window closes for the ball to travel; touching the
        ball then ends the episode (terminated). The episode lasts window + settle_time
        (``time_limit`` is a hard cap on top).
      target_distance: (min, max) metres from the ball's start to the fixed target.
      start_distance: (min, max) metres between the player and the ball.
    """

    time_limit: float = 9.0
    window: tuple[float, float] = (2.0, 6.0)
    settle_time: float = 3.0
    target_distance: tuple[float, float] = (5.0, 12.0)
    start_distance: tuple[float, float] = (0.6, 1.5)

    def validate(self) -> None:
        super().validate()
        _check_range("window", self.window)
        _check_range("target_distance", self.target_distance)
        _check_range("start_distance", self.start_distance)
        if self.settle_time < 0:
            raise ValueError(f"settle_time must be >= 0 seconds, got {self.settle_time!r}")
