"""Checks on user input shared by every environment of the suite (football and drills).

Constructor keywords are checked up front, each error naming the keyword, the value
and the accepted range; actions are checked on every step (``check_action``) before
anything in the env moves, so a rejected action leaves the env as it was.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from numbers import Integral, Real
from typing import Any

import numpy as np

from football_env import constants

#: Largest arena half length (m) accepted for a fixed ``pitch_half_size``: the largest arena
#: the env samples (11 v 11 at 350 m^2 per player and dm_control's 4:3, 101 x 76 m).
MAX_PITCH_HALF_SIZE = math.ceil(
    50 * math.sqrt(22 * constants.MAX_AREA_PER_PLAYER / constants.PITCH_ASPECT_RATIO)) / 100
#: Highest ball centre (m) ``reset(options={"ball_pos": (x, y, z)})`` accepts: dm_control's
#: hoarding height (``soccer.pitch._WALL_HEIGHT``).
MAX_BALL_HEIGHT = 10.0
#: Largest heading magnitude (rad) ``reset(options={"player_yaw": ...})`` accepts: both the
#: [-pi, pi] and the [0, 2 pi] conventions.
MAX_YAW = 2 * math.pi
#: Largest render frame side (pixels).
MAX_RENDER_SIZE = 8192
#: dtype kinds accepted for actions: bool, signed and unsigned integers, floats.
_NUMERIC_KINDS = "biuf"


def _is_real(value: Any) -> bool:
    return isinstance(value, Real) and not isinstance(value, (bool, np.bool_))


def check_bool(name: str, value: Any) -> bool:
    """A flag: ``True`` or ``False`` (NumPy bools too), nothing else."""
    if not isinstance(value, (bool, np.bool_)):
        raise TypeError(f"{name} must be True or False, got {value!r}")
    return bool(value)


def check_int(name: str, value: Any, low: int, high: int) -> int:
    """An integer (not a bool) in ``[low, high]``."""
    if not isinstance(value, Integral) or isinstance(value, (bool, np.bool_)):
        raise TypeError(f"{name} must be an integer in [{low}, {high}], got {value!r}")
    if not low <= value <= high:
        raise ValueError(f"{name} must be an integer in [{low}, {high}], got {value!r}")
    return int(value)


def check_number(name: str, value: Any, unit: str = "seconds", minimum: float = 0.0,
                 strict: bool = True) -> float:
    """A finite real number (not a bool) above ``minimum`` (``>=`` when not ``strict``)."""
    accepted = f"a finite number of {unit} {'>' if strict else '>='} {minimum}"
    if not _is_real(value):
        raise TypeError(f"{name} must be {accepted}, got {value!r}")
    value = float(value)
    if not math.isfinite(value) or (value <= minimum if strict else value < minimum):
        raise ValueError(f"{name} must be {accepted}, got {value!r}")
    return value


def check_timesteps(physics_timestep: Any, control_timestep: Any) -> tuple[float, float]:
    """Both positive and finite, ``control_timestep`` a whole multiple of ``physics_timestep``."""
    physics = check_number("physics_timestep", physics_timestep)
    control = check_number("control_timestep", control_timestep)
    substeps = round(control / physics)
    if substeps < 1 or abs(substeps * physics - control) > 1e-9:
        raise ValueError(
            f"physics_timestep ({physics} s) must divide control_timestep ({control} s) "
            f"a whole number of times"
        )
    return physics, control


def check_time_limit(time_limit: Any, control_timestep: float) -> float:
    """Episode length: finite seconds, at least one control step."""
    if not _is_real(time_limit):
        raise TypeError(f"time_limit must be a finite number of seconds >= one control step "
                        f"({control_timestep} s), got {time_limit!r}")
    value = float(time_limit)
    if not math.isfinite(value) or value < control_timestep - 1e-9:
        raise ValueError(f"time_limit must be a finite number of seconds >= one control step "
                         f"({control_timestep} s), got {time_limit!r}")
    return value


def check_seed(seed: Any, name: str = "seed") -> int | None:
    """A seed: None or a non-negative integer (NumPy integers too; not a bool, a float, a
    string or a list, which NumPy would take as entropy of another kind)."""
    if seed is None:
        return None
    if not isinstance(seed, Integral) or isinstance(seed, (bool, np.bool_)):
        raise TypeError(f"{name} must be None or a non-negative integer, got {seed!r}")
    if seed < 0:
        raise ValueError(f"{name} must be None or a non-negative integer, got {seed!r}")
    return int(seed)


def pitch_limits() -> tuple[tuple[float, float], float]:
    """(minimum half length, minimum half width) and the maximum half length, metres.

    The minimum leaves a field of at least 2 m around the goal mouth (``Scene.set_pitch``);
    the maximum is the largest arena the env samples (``MAX_PITCH_HALF_SIZE``). A field is
    never wider than long.
    """
    depth, half_goal, _ = constants.GOAL_SIZE
    min_width = half_goal + 2 * depth + 1.0
    return (min_width, min_width), MAX_PITCH_HALF_SIZE


def check_pitch_half_size(value: Any, allow_none: bool = True) -> tuple[float, float] | None:
    """Arena half extents ``(length, width)`` in metres, within ``pitch_limits()``:
    ``min <= half_width <= half_length <= MAX_PITCH_HALF_SIZE``."""
    if value is None and allow_none:
        return None
    (min_length, min_width), largest = pitch_limits()
    accepted = (f"(half_length, half_width) in metres with {min_width:.2f} <= half_width <= "
                f"half_length <= {largest} (the largest arena the env samples; a field is "
                "longer than wide)")
    try:
        length, width = value
    except (TypeError, ValueError):
        raise ValueError(f"pitch_half_size must be {accepted}, got {value!r}") from None
    if not (_is_real(length) and _is_real(width)):
        raise TypeError(f"pitch_half_size must be {accepted}, got {value!r}")
    length, width = float(length), float(width)
    if not (min_length <= length <= largest and min_width <= width <= length):
        raise ValueError(f"pitch_half_size must be {accepted}, got {value!r}")
    return length, width


def check_choice(name: str, value: Any, choices: Sequence[Any]) -> Any:
    if value not in choices:
        raise ValueError(f"{name} must be one of {list(choices)}, got {value!r}")
    return value


def check_callable(name: str, value: Any, signature: str) -> Callable:
    if not callable(value):
        raise TypeError(f"{name} must be a callable {signature}, got {value!r}")
    return value


def check_render(render_mode: Any, modes: Sequence[str], width: Any, height: Any) -> None:
    """``render_mode`` None or one of ``modes``; frame sides integers in [1, MAX_RENDER_SIZE],
    or None (the renderer's default size)."""
    if render_mode is not None:
        check_choice("render_mode", render_mode, [*modes, None])
    if width is not None:
        check_int("render_width", width, 1, MAX_RENDER_SIZE)
    if height is not None:
        check_int("render_height", height, 1, MAX_RENDER_SIZE)


def _dtype_problem(action: Any) -> str | None:
    """Why ``action``'s element type is not accepted, or None."""
    if isinstance(action, np.ma.MaskedArray):
        return "a masked array (np.ma): pass plain values, masked entries have no action"
    dtype = getattr(action, "dtype", None)
    if dtype is None:
        return None
    if "bfloat16" in str(dtype):
        return f"of dtype {dtype}: convert it to float32 first (bfloat16 is not a NumPy float)"
    kind = getattr(dtype, "kind", None)
    if kind is not None and kind not in _NUMERIC_KINDS:
        return f"of dtype {dtype}: expected real numbers (float or int)"
    return None


def check_action(agent: str, action: Any, size: int) -> np.ndarray:
    """Returns ``action`` as a float64 (size,) array clipped to [-1, 1] (the documented
    treatment of out-of-range actions), or raises a ``ValueError`` naming the problem.

    Accepted: real numbers (NumPy arrays of bool / int / float, lists, CPU tensors of a
    NumPy-convertible float type). Rejected: complex, strings and objects, masked
    arrays, bfloat16 (whose conversion would silently round), NaN / inf, wrong shapes.
    """
    return check_actions(action, (size,), f"action for {agent!r}")


def check_actions(actions: Any, shape: tuple[int, ...], what: str = "actions") -> np.ndarray:
    """``actions`` as float64 of ``shape`` clipped to [-1, 1], or a ``ValueError`` that starts
    with ``what``: ``check_action``'s rules for a whole batch (the vector envs use it)."""
    if type(actions) is not np.ndarray or actions.dtype.kind not in _NUMERIC_KINDS:
        problem = _dtype_problem(actions)
        if problem is not None:
            raise ValueError(f"{what} is {problem}")
        try:
            actions = np.asarray(actions)
        except (TypeError, ValueError, RuntimeError) as error:
            raise ValueError(f"{what} must be real numbers of shape {shape}, "
                             f"got {actions!r}") from error
        if actions.dtype.kind not in _NUMERIC_KINDS:
            raise ValueError(f"{what} must be numeric (real numbers), got "
                             f"dtype {actions.dtype}: {actions!r}")
    if actions.shape != shape:
        raise ValueError(f"{what} must have shape {shape}, got {actions.shape}")
    array = actions.astype(np.float64)
    if not np.isfinite(array).all():
        bad = tuple(int(i) for i in np.argwhere(~np.isfinite(array))[0])
        raise ValueError(f"{what} contains NaN or inf (first at index {bad})")
    # np.clip's bits for finite values, without its Python-level dispatch
    return np.minimum(np.maximum(array, -1.0, out=array), 1.0, out=array)
