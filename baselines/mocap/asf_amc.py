"""Readers for the CMU ASF (skeleton) and AMC (motion) text formats.

ASF/AMC as distributed by the CMU Graphics Lab (http://mocap.cs.cmu.edu):
120 frames per second, angles in degrees, lengths in ASF length units
(``:units length 0.45`` means 1 unit = 1/0.45 inch, i.e. ``LENGTH_TO_METRES``
metres, the constant of ``dm_control/suite/utils/parse_amc.py``). Files may use
CRLF line endings and carry ``#`` comment lines anywhere.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

#: Metres per ASF/AMC length unit (dm_control ``parse_amc.CONVERSION_LENGTH``).
LENGTH_TO_METRES = 0.056444
#: Frame rate of the CMU database (Hz).
AMC_FRAME_RATE = 120.0


@dataclass(frozen=True)
class Bone:
    """One ASF bone: its rotational degrees of freedom in AMC order and its length (units)."""

    name: str
    dof: tuple[str, ...]
    length: float
    axis: tuple[float, float, float] = (0.0, 0.0, 0.0)


@dataclass
class Skeleton:
    """A parsed ASF file: the bones by name and the root channel order."""

    bones: dict[str, Bone]
    root_order: tuple[str, ...] = ("TX", "TY", "TZ", "RX", "RY", "RZ")
    length_unit: float = 0.45
    hierarchy: dict[str, list[str]] = field(default_factory=dict)

    def joint_names(self) -> list[str]:
        """Names ``bone + dof`` (``lfemurrz``) of every rotational DoF, in bone order."""
        return [b.name + d for b in self.bones.values() for d in b.dof]


#: Largest ASF / AMC file read (bytes): the CMU files are at most a few MB.
MAX_FILE_BYTES = 64 << 20


def _lines(path: str | Path) -> list[tuple[int, str]]:
    """(line number, text) of the non-empty, non-comment lines of ``path``."""
    path = Path(path)
    size = path.stat().st_size
    if size > MAX_FILE_BYTES:
        raise ValueError(f"{path}: {size} bytes, larger than the {MAX_FILE_BYTES}-byte limit "
                         "of an ASF / AMC file")
    lines = ((n, ln.strip()) for n, ln in enumerate(path.read_text("latin-1").splitlines(), 1))
    return [(n, ln) for n, ln in lines if ln and not ln.startswith("#")]


def _number(token: str, path: str | Path, n: int) -> float:
    """A finite number from line ``n`` of ``path``; a ``ValueError`` naming both otherwise."""
    try:
        value = float(token)
    except ValueError:
        raise ValueError(f"{path}: line {n}: {token!r} is not a number") from None
    if not np.isfinite(value):
        raise ValueError(f"{path}: line {n}: value {token!r} is not finite")
    return value


def parse_asf(path: str | Path) -> Skeleton:
    """Parses an ASF file (bones, DoF order, lengths, root order, hierarchy); a malformed
    line is a ``ValueError`` naming the file and the line."""
    bones: dict[str, Bone] = {}
    root_order = ("TX", "TY", "TZ", "RX", "RY", "RZ")
    length_unit = 0.45
    hierarchy: dict[str, list[str]] = {}
    section = None
    current: dict | None = None
    for n, line in _lines(path):
        if line.startswith(":"):
            section = line.split()[0][1:]
            continue
        tokens = line.split()
        key = tokens[0]
        needs = {"length": 2, "name": 2, "axis": 4}.get(key, 1)
        if len(tokens) < needs and section in ("units", "bonedata"):
            raise ValueError(f"{path}: line {n}: {key!r} needs {needs - 1} value(s): {line!r}")
        if section == "units" and key == "length":
            length_unit = _number(tokens[1], path, n)
            if length_unit <= 0:
                raise ValueError(f"{path}: line {n}: length unit must be positive")
        elif section == "root" and key == "order":
            root_order = tuple(t.upper() for t in tokens[1:])
        elif section == "bonedata":
            if key == "begin":
                current = {"dof": (), "length": 0.0, "axis": (0.0, 0.0, 0.0)}
            elif key == "end" and current is not None:
                if "name" not in current:
                    raise ValueError(f"{path}: line {n}: bone without a name")
                bones[current["name"]] = Bone(**current)
                current = None
            elif current is not None:
                if key == "name":
                    current["name"] = tokens[1]
                elif key == "dof":
                    current["dof"] = tuple(t.lower() for t in tokens[1:])
                elif key == "length":
                    current["length"] = _number(tokens[1], path, n)
                elif key == "axis":
                    current["axis"] = tuple(_number(t, path, n) for t in tokens[1:4])
        elif section == "hierarchy" and key not in ("begin", "end"):
            hierarchy[key] = tokens[1:]
    if not bones:
        raise ValueError(f"{path}: no :bonedata found; is this an ASF file?")
    if sorted(root_order) != sorted(("TX", "TY", "TZ", "RX", "RY", "RZ")):
        raise ValueError(f"{path}: root order {root_order} must name TX TY TZ RX RY RZ")
    return Skeleton(bones=bones, root_order=root_order, length_unit=length_unit,
                    hierarchy=hierarchy)


@dataclass
class Motion:
    """A parsed AMC file: root channels (T, 6) and per-joint angles in degrees (T,) each."""

    root: np.ndarray
    joints: dict[str, np.ndarray]
    root_order: tuple[str, ...]
    frame_rate: float = AMC_FRAME_RATE

    @property
    def num_frames(self) -> int:
        return int(self.root.shape[0])


def parse_amc(path: str | Path, skeleton: Skeleton) -> Motion:
    """Parses an AMC file against its skeleton (each bone line read with the bone's DoF
    order); a frame without a root line, a bone line with the wrong number of values
    (ragged), an unknown bone or a NaN / inf angle is a ``ValueError`` naming the file, the
    line and the frame."""
    frames: list[dict[str, list[float]]] = []
    sizes = {"root": len(skeleton.root_order),
             **{b.name: len(b.dof) for b in skeleton.bones.values()}}
    for n, line in _lines(path):
        if line.startswith(":"):
            continue
        tokens = line.split()
        if len(tokens) == 1 and tokens[0].isdigit():
            frames.append({})
            continue
        if not frames:
            raise ValueError(f"{path}: line {n}: bone line before the first frame number: "
                             f"{line!r}")
        bone, values = tokens[0], tokens[1:]
        where = f"line {n} (frame {len(frames)})"
        if bone not in sizes:
            raise ValueError(f"{path}: {where}: bone {bone!r} is not in the skeleton")
        if len(values) != sizes[bone]:
            raise ValueError(f"{path}: {where}: bone {bone!r} has {len(values)} values, its "
                             f"ASF degrees of freedom need {sizes[bone]}")
        try:
            frames[-1][bone] = [_number(v, path, n) for v in values]
        except ValueError as error:
            raise ValueError(f"{error} (frame {len(frames)})") from None
    if not frames:
        raise ValueError(f"{path}: no frames found; is this an AMC file?")
    missing = [k + 1 for k, f in enumerate(frames) if "root" not in f]
    if missing:
        raise ValueError(f"{path}: frame {missing[0]} has no root line ({len(missing)} "
                         "frame(s) without one)")
    root = np.array([f["root"] for f in frames], dtype=np.float64)
    joints: dict[str, np.ndarray] = {}
    for bone in skeleton.bones.values():
        if not bone.dof:
            continue
        values = np.array([f.get(bone.name, [0.0] * len(bone.dof)) for f in frames])
        for k, d in enumerate(bone.dof):
            joints[bone.name + d] = values[:, k]
    return Motion(root=root, joints=joints, root_order=skeleton.root_order)
