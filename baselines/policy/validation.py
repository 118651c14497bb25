"""Bounds on every size a policy file's JSON declares, checked before anything is allocated.

A policy file may come from someone else (``README``, "Security and robustness"): its JSON
decides how large the recurrent state, the layers and the tensors are, so a crafted
``lstm_size: 1e9`` would allocate gigabytes before any tensor is compared. ``check_sizes``
rejects every size-like field outside :data:`LIMITS` (and any tensor table larger than
:data:`MAX_PARAMETERS` numbers) with one line naming the file, the field and the bound. The
bounds are far above any network of this project (the paper's agents have a few million
parameters).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

#: Largest JSON metadata a loader reads (bytes).
MAX_METADATA_BYTES = 16 * 2**20
#: (low, high) of each integer size of ``architecture`` and of ``action_size``.
LIMITS: dict[str, tuple[int, int]] = {
    "layer_width": (1, 8192),  # every entry of encoder / player encoder / head sizes
    "layers": (1, 16),  # entries of each of those lists
    "attention_heads": (1, 64),
    "attention_dim": (1, 4096),
    "lstm_size": (1, 8192),
    "action_size": (1, 4096),
    "observation_dim": (0, 100_000),  # every dimension of a shape (0: e.g. no teammates)
    "observation_rank": (1, 4),
}
#: Largest number of float values all tensors of one file may hold together (1 GiB float32).
MAX_PARAMETERS = 2**28


def _where(where: str, field: str) -> str:
    return f"{where}: {field}"


def check_int(value: Any, where: str, field: str, limit: str) -> int:
    """``value`` as an int if it is an integer inside ``LIMITS[limit]``, else ValueError."""
    low, high = LIMITS[limit]
    ok = isinstance(value, int) and not isinstance(value, bool) and low <= value <= high
    if not ok:
        raise ValueError(f"{_where(where, field)} = {value!r}, expected an integer in "
                         f"[{low}, {high}]")
    return int(value)


def _check_sizes(values: Any, where: str, field: str, allow_empty: bool = False) -> None:
    low, high = LIMITS["layers"]
    if not isinstance(values, list) or not (0 if allow_empty else low) <= len(values) <= high:
        raise ValueError(f"{_where(where, field)} = {values!r}, expected a list of "
                         f"{'0' if allow_empty else low}-{high} layer widths")
    for i, v in enumerate(values):
        check_int(v, where, f"{field}[{i}]", "layer_width")


def check_shape(shape: Any, where: str, field: str, limit: str = "observation_dim",
                rank: tuple[int, int] | None = None) -> tuple[int, ...]:
    """A shape (list of ints), each dimension within ``LIMITS[limit]``."""
    low, high = rank or LIMITS["observation_rank"]
    if not isinstance(shape, list) or not low <= len(shape) <= high:
        raise ValueError(f"{_where(where, field)} = {shape!r}, expected a shape of rank "
                         f"{low}-{high}")
    return tuple(check_int(d, where, f"{field}[{i}]", limit) for i, d in enumerate(shape))


def check_sizes(meta: Mapping[str, Any], where: str) -> None:
    """Every size-like field of a policy file's metadata within bounds (module docstring)."""
    arch = meta["architecture"]
    if not isinstance(arch, Mapping):
        raise ValueError(f"{where}: architecture must be a JSON object")
    for key in ("encoder_sizes", "policy_head_sizes"):
        _check_sizes(arch.get(key), where, f"architecture.{key}")
    _check_sizes(arch.get("player_encoder_sizes"), where, "architecture.player_encoder_sizes",
                 allow_empty=True)
    for key in ("attention_heads", "attention_dim", "lstm_size"):
        check_int(arch.get(key), where, f"architecture.{key}", key)
    check_int(meta.get("action_size"), where, "action_size", "action_size")
    shapes = arch.get("observation_shapes")
    if not isinstance(shapes, Mapping) or not shapes:
        raise ValueError(f"{where}: architecture.observation_shapes must map observation keys "
                         "to shapes")
    if len(shapes) > 256:
        raise ValueError(f"{where}: architecture.observation_shapes has {len(shapes)} keys, "
                         "expected at most 256")
    for key, shape in shapes.items():
        check_shape(shape, where, f"architecture.observation_shapes[{key!r}]")
    for table in ("tensors", "critic_tensors"):
        tensors = meta.get(table) or {}
        if not isinstance(tensors, Mapping):
            raise ValueError(f"{where}: {table} must map tensor names to shapes")
        total = 0
        for name, shape in tensors.items():
            dims = check_shape(shape, where, f"{table}[{name!r}]", "observation_dim", (0, 4))
            total += math.prod(dims)
            if total > MAX_PARAMETERS:
                raise ValueError(f"{where}: {table} declare more than {MAX_PARAMETERS} values "
                                 f"in all (at {name!r}), the most a policy file may hold")
