"""Crafted recordings, clip files and mocap (npz zip bomb, oversized HDF5 declarations, NaN,
ragged AMC, bad ASF): each gives a one-line error naming the file, within ``CAP_MB``."""

from __future__ import annotations

import json
import struct
import zipfile
import zlib

import numpy as np
import pytest

from tests.security.capped import CAP_MB, all_one_line_errors, run_capped

SETUP = """
from baselines.analysis.recording import load_recording
from baselines.mocap.asf_amc import parse_amc, parse_asf
from baselines.mocap.clip import load_clips
from baselines.mocap.hdf5 import CMU_MOCAP_JOINTS, load_hdf5_clips
"""


def zip_bomb(path, gib: float = 1.5) -> int:
    """An npz whose member ``time.npy`` is ``gib`` GiB of zeros (float64), deflated to about
    1 MB: a real zip bomb (valid sizes and CRC). Returns its uncompressed size."""
    chunk = bytes(16 << 20)
    count = int(gib * 64)
    header = {"descr": "<f8", "fortran_order": False, "shape": (count * len(chunk) // 8,)}
    import io

    buf = io.BytesIO()
    np.lib.format.write_array_header_1_0(buf, header)
    head = buf.getvalue()
    deflate = zlib.compressobj(9, zlib.DEFLATED, -15)
    data_head = deflate.compress(head) + deflate.flush(zlib.Z_FULL_FLUSH)
    block = deflate.compress(chunk) + deflate.flush(zlib.Z_FULL_FLUSH)  # the same every time
    tail = deflate.flush()
    crc = zlib.crc32(head)
    for _ in range(count):
        crc = zlib.crc32(chunk, crc)
    size = len(head) + count * len(chunk)
    compressed = len(data_head) + count * len(block) + len(tail)
    name = b"time.npy"
    local = struct.pack("<4s5H3L2H", b"PK\x03\x04", 45, 0, 8, 0, 0x21, crc, 0xFFFFFFFF,
                        0xFFFFFFFF, len(name), 20)
    zip64 = struct.pack("<2H2Q", 1, 16, size, compressed)
    with open(path, "wb") as f:
        f.write(local + name + zip64 + data_head)
        for _ in range(count):
            f.write(block)
        f.write(tail)
        offset_cd = f.tell()
        central = struct.pack("<4s6H3L5H2L", b"PK\x01\x02", 45, 45, 0, 8, 0, 0x21, crc,
                              0xFFFFFFFF, 0xFFFFFFFF, len(name), 20, 0, 0, 0, 0, 0)
        f.write(central + name + zip64)
        end_cd = f.tell()
        f.write(struct.pack("<4s4H2LH", b"PK\x05\x06", 0, 0, 1, 1, end_cd - offset_cd,
                            offset_cd, 0))
    with zipfile.ZipFile(path, "a") as z, z.open("header.npy", "w") as f:  # a valid header
        np.lib.format.write_array(f, np.array(json.dumps(
            {"format_version": 1, "agents": ["home_0", "away_0"], "team_size": 1,
             "control_timestep": 0.03, "reward_names": [], "metadata": {}})))
    return size


@pytest.fixture(scope="module")
def bomb(tmp_path_factory):
    path = tmp_path_factory.mktemp("bomb") / "match.npz"
    size = zip_bomb(path)
    with zipfile.ZipFile(path) as z:  # what the bomb is: a real, valid archive
        assert z.getinfo("time.npy").file_size == size > 1.5e9
    assert path.stat().st_size < 2e6
    return path


ASF = """# a two-bone skeleton
:version 1.10
:units
  mass 1.0
  length 0.45
  angle deg
:root
   order TX TY TZ RX RY RZ
   axis XYZ
:bonedata
  begin
     id 1
     name lfemur
     direction 0 -1 0
     length 7.0
     axis 0 0 20 XYZ
     dof rx ry rz
  end
:hierarchy
  begin
    root lfemur
  end
"""


def amc(frames):
    return ":FULLY-SPECIFIED\n:DEGREES\n" + "".join(
        f"{i + 1}\n{body}\n" for i, body in enumerate(frames))


GOOD_FRAME = "root 0 17 0 0 0 0\nlfemur 1 2 3"


def _hdf5(path, dt=0.05, joints=None, declare=None):
    import h5py

    with h5py.File(path, "w") as f:
        g = f.create_group("walk")
        g.attrs["dt"] = dt
        w = g.create_group("walkers/walker_0")
        rows = {"position": 3, "quaternion": 4, "joints": 56, "velocity": 3,
                "angular_velocity": 3, "joints_velocity": 56}
        for name, n in rows.items():
            if declare and name == declare[0]:
                w.create_dataset(name, shape=declare[1], dtype="f8")  # declared, never written
                continue
            value = np.zeros((n, 6))
            if name == "quaternion":
                value[0] = 1.0
            if name == "joints" and joints is not None:
                value = joints
            w.create_dataset(name, data=value)


def test_crafted_mocap_and_recording_files(tmp_path, bomb):
    pytest.importorskip("h5py")
    files = {}

    def write(name, text):
        files[name] = tmp_path / name
        files[name].write_text(text)

    write("s.asf", ASF)
    write("nan.amc", amc([GOOD_FRAME, "root 0 17 0 0 0 0\nlfemur nan 2 3"]))
    write("inf.amc", amc([GOOD_FRAME, "root 0 inf 0 0 0 0\nlfemur 1 2 3"]))
    write("ragged.amc", amc([GOOD_FRAME, "root 0 17 0 0 0 0\nlfemur 1 2"]))
    write("noroot.amc", amc([GOOD_FRAME, "lfemur 1 2 3"]))
    write("unknown.amc", amc([GOOD_FRAME + "\nrhand 1"]))
    write("word.amc", amc(["root 0 17 0 0 zero 0\nlfemur 1 2 3"]))
    write("length.asf", ASF.replace("length 7.0", "length seven"))
    write("axis.asf", ASF.replace("axis 0 0 20 XYZ", "axis 0"))
    write("noname.asf", ASF.replace("name lfemur", ""))
    write("empty.asf", ":version 1.10\n")
    write("order.asf", ASF.replace("order TX TY TZ RX RY RZ", "order TX TY"))
    np.savez(tmp_path / "evil_names.npz", names=np.array(["../../evil"]), dt=np.array([0.03]),
             joint_names=np.array(["j"]), qpos_0=np.zeros((3, 8)), qvel_0=np.zeros((3, 7)))
    files["evil_names.npz"] = tmp_path / "evil_names.npz"
    for name, kwargs in {"dt_huge.h5": {"dt": 1e6}, "dt_nan.h5": {"dt": float("nan")},
                         "dt_negative.h5": {"dt": -0.05},
                         "declared.h5": {"declare": ("joints", (56, 200_000_000))},
                         "ragged.h5": {"declare": ("velocity", (3, 7))},
                         "nan_joints.h5": {"joints": np.where(np.eye(56, 6, -3) > 0, np.nan,
                                                              0.0)}}.items():
        files[name] = tmp_path / name
        _hdf5(files[name], **kwargs)
    asf = repr(str(files["s.asf"]))
    cases = {
        "bomb recording": f"load_recording({str(bomb)!r})",
        "bomb clips": f"load_clips({str(bomb)!r})",
        "clip names": f"load_clips({str(files['evil_names.npz'])!r})",
        **{name: f"parse_amc({str(files[name])!r}, parse_asf({asf}))"
           for name in files if name.endswith(".amc")},
        **{name: f"parse_asf({str(files[name])!r})" for name in files
           if name.endswith(".asf") and name != "s.asf"},
        **{name: f"load_hdf5_clips({str(files[name])!r}, tuple(CMU_MOCAP_JOINTS), dt=0.03)"
           for name in files if name.endswith(".h5")},
    }
    results = run_capped(cases, SETUP)
    expected = {
        "bomb recording": (bomb, "arrays declare more than the 1073741824-byte limit of a "
                                 "recording (array 'time'"),
        "bomb clips": (bomb, "limit of a clip file"),
        "clip names": (files["evil_names.npz"], "clip name '../../evil' is not a plain file "
                                                "name"),
        "nan.amc": (files["nan.amc"], "line 8: value 'nan' is not finite (frame 2)"),
        "inf.amc": (files["inf.amc"], "line 7: value 'inf' is not finite (frame 2)"),
        "ragged.amc": (files["ragged.amc"], "line 8 (frame 2): bone 'lfemur' has 2 values, its "
                                            "ASF degrees of freedom need 3"),
        "noroot.amc": (files["noroot.amc"], "frame 2 has no root line"),
        "unknown.amc": (files["unknown.amc"], "bone 'rhand' is not in the skeleton"),
        "word.amc": (files["word.amc"], "line 4: 'zero' is not a number"),
        "length.asf": (files["length.asf"], "'seven' is not a number"),
        "axis.asf": (files["axis.asf"], "'axis' needs 3 value(s)"),
        "noname.asf": (files["noname.asf"], "bone without a name"),
        "empty.asf": (files["empty.asf"], "no :bonedata found"),
        "order.asf": (files["order.asf"], "root order ('TX', 'TY') must name"),
        "dt_huge.h5": (files["dt_huge.h5"], "trajectory 'walk': dt must be a number of seconds "
                                            "in (0, 1.0], got 1000000.0"),
        "dt_nan.h5": (files["dt_nan.h5"], "dt must be a number of seconds"),
        "dt_negative.h5": (files["dt_negative.h5"], "got -0.05"),
        "declared.h5": (files["declared.h5"], "dataset 'joints' has shape (56, 200000000), "
                                              "expected (56, T) with T <= 432000"),
        "ragged.h5": (files["ragged.h5"], "datasets disagree on the number of steps"),
        "nan_joints.h5": (files["nan_joints.h5"], "dataset 'joints' has NaN or inf values "
                                                  "(first at step 0)"),
    }
    assert set(results) == set(expected)
    all_one_line_errors(results, expected)
    assert CAP_MB <= 256  # the bomb (1.6 GB) and the declared dataset (83 GiB) stayed unread
