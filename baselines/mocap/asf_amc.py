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


def _lines(path: str | Path) -> list[str]:
    text = Path(path).read_text(encoding="latin-1")
    lines = (ln.strip() for ln in text.splitlines())
    return [ln for ln in lines if ln and not ln.startswith("#")]


def parse_asf(path: str | Path) -> Skeleton:
    """Parses an ASF file (bones, DoF order, lengths, root order, hierarchy)."""
    lines = _lines(path)
    bones: dict[str, Bone] = {}
    root_order = ("TX", "TY", "TZ", "RX", "RY", "RZ")
    length_unit = 0.45
    hierarchy: dict[str, list[str]] = {}
    section = None
    current: dict | None = None
    for line in lines:
        if line.startswith(":"):
            parts = line.split()
            section = parts[0][1:]
            continue
        tokens = line.split()
        if section == "units" and tokens[0] == "length":
            length_unit = float(tokens[1])
        elif section == "root" and tokens[0] == "order":
            root_order = tuple(t.upper() for t in tokens[1:])
        elif section == "bonedata":
            if tokens[0] == "begin":
                current = {"dof": (), "length": 0.0, "axis": (0.0, 0.0, 0.0)}
            elif tokens[0] == "end" and current is not None:
                bones[current["name"]] = Bone(**current)
                current = None
            elif current is not None:
                key = tokens[0]
                if key == "name":
                    current["name"] = tokens[1]
                elif key == "dof":
                    current["dof"] = tuple(t.lower() for t in tokens[1:])
                elif key == "length":
                    current["length"] = float(tokens[1])
                elif key == "axis":
                    current["axis"] = tuple(float(t) for t in tokens[1:4])
        elif section == "hierarchy" and tokens[0] not in ("begin", "end"):
            hierarchy[tokens[0]] = tokens[1:]
    if not bones:
        raise ValueError(f"{path}: no :bonedata found; is this an ASF file?")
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
    """Parses an AMC file against its skeleton (each bone line read with the bone's DoF order)."""
    frames: list[dict[str, list[float]]] = []
    for line in _lines(path):
        if line.startswith(":"):
            continue
        tokens = line.split()
        if len(tokens) == 1 and tokens[0].isdigit():
            frames.append({})
            continue
        if not frames:
            raise ValueError(f"{path}: bone line before the first frame number: {line!r}")
        frames[-1][tokens[0]] = [float(v) for v in tokens[1:]]
    if not frames:
        raise ValueError(f"{path}: no frames found; is this an AMC file?")
    root = np.array([f["root"] for f in frames], dtype=np.float64)
    if root.shape[1] != len(skeleton.root_order):
        raise ValueError(f"{path}: root has {root.shape[1]} channels, ASF order "
                         f"{skeleton.root_order}")
    joints: dict[str, np.ndarray] = {}
    for bone in skeleton.bones.values():
        if not bone.dof:
            continue
        values = np.array([f.get(bone.name, [0.0] * len(bone.dof)) for f in frames])
        for k, d in enumerate(bone.dof):
            joints[bone.name + d] = values[:, k]
    return Motion(root=root, joints=joints, root_order=skeleton.root_order)
