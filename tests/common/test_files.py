"""The shared file helpers: written files' modes, safe JSON / npz reading, paths inside a
folder, plain names, and the signatures of private resume files."""

from __future__ import annotations

import json
import os
import stat
import zipfile

import numpy as np
import pytest

from baselines.common import signing
from baselines.common.files import (
    atomic_path,
    check_npz,
    inside,
    plain_name,
    read_json,
    reading,
    write_json,
)


@pytest.mark.parametrize("umask", [0o022, 0o077, 0o002])
def test_atomic_writes_get_the_mode_open_would_give(tmp_path, umask):
    old = os.umask(umask)
    try:
        write_json(tmp_path / "report.json", {"a": 1})
        with open(tmp_path / "plain.txt", "w") as f:
            f.write("x")
        with atomic_path(tmp_path / "policy.safetensors") as tmp:
            tmp.write_bytes(b"x")
    finally:
        os.umask(old)
    expected = stat.S_IMODE(os.stat(tmp_path / "plain.txt").st_mode)
    assert expected == 0o666 & ~umask
    for name in ("report.json", "policy.safetensors"):
        assert stat.S_IMODE(os.stat(tmp_path / name).st_mode) == expected, name


@pytest.mark.parametrize("content, problem", [
    (b'{"counters": {"env_steps": 1', "not a readable state file (JSONDecodeError"),
    (b"\x80\x81 not text", "not a readable state file (UnicodeDecodeError"),
    (b"[" * 200_000 + b"]" * 200_000, "nested too deeply"),
    (b" " * 2000, "not a readable state file"),
])
def test_bad_json_is_one_line_naming_the_file(tmp_path, content, problem):
    path = tmp_path / "league.json"
    path.write_bytes(content)
    with pytest.raises(ValueError) as info:
        read_json(path, what="state file")
    message = str(info.value)
    assert message.startswith(f"{path}: ") and problem in message and "\n" not in message


def test_json_over_the_cap_is_refused_before_reading(tmp_path):
    path = tmp_path / "config.json"
    path.write_text(json.dumps({"x": "y" * 5000}))
    with pytest.raises(ValueError, match=r"config\.json: JSON file of 5\d\d\d bytes is larger "
                                         r"than the 1000-byte limit"):
        read_json(path, max_bytes=1000)
    with pytest.raises(ValueError, match=r"missing\.json: JSON file not found"):
        read_json(tmp_path / "missing.json")


def test_reading_names_the_file_and_the_problem(tmp_path):
    path = tmp_path / "league.json"
    with pytest.raises(ValueError, match=r"league\.json: not a valid state \(key 'counters' is "
                                         r"missing\)"):
        with reading(path, "state"):
            {}["counters"]
    with pytest.raises(ValueError, match=r"league\.json: not a valid state \(TypeError: "):
        with reading(path, "state"):
            len(3)


def test_inside_rejects_paths_that_leave_the_folder(tmp_path):
    root = tmp_path / "run"
    (root / "agents").mkdir(parents=True)
    (tmp_path / "victim").mkdir()
    (tmp_path / "victim" / "x.pt").write_bytes(b"precious")
    assert inside(root, "agents/agent_0.1.pt") == root / "agents" / "agent_0.1.pt"
    for bad, problem in [("../victim/x.pt", "leads outside"),
                         ("agents/../../victim/x.pt", "leads outside"),
                         (str(tmp_path / "victim" / "x.pt"), "is absolute"),
                         ("", "non-empty relative path"), (3, "non-empty relative path"),
                         (".", "leads outside")]:
        with pytest.raises(ValueError, match=problem):
            inside(root, bad, "agent file")
    (root / "agents" / "link.pt").symlink_to(tmp_path / "victim" / "x.pt")
    with pytest.raises(ValueError, match="leads outside"):
        inside(root, "agents/link.pt")


@pytest.mark.parametrize("name", ["../evil", "/etc/passwd", ".hidden", "a/b", "", "x" * 201,
                                  "nul\x00", 5])
def test_names_read_from_files_must_be_plain(name):
    with pytest.raises(ValueError, match="is not a plain file name"):
        plain_name(name, "clip name")


def test_plain_names_pass():
    for name in ("02_01-0", "CMU_016_22", "cmuv2019_001", "a.b+c"):
        assert plain_name(name) == name


def _npz_declaring(path, shape, dtype="<f8"):
    """An npz whose single member's header declares ``shape`` but holds no data."""
    header = {"descr": dtype, "fortran_order": False, "shape": shape}
    with zipfile.ZipFile(path, "w") as z, z.open("time.npy", "w") as f:
        np.lib.format.write_array_header_1_0(f, header)


def test_npz_declared_sizes_are_checked_before_decompressing(tmp_path):
    ok = tmp_path / "ok.npz"
    np.savez_compressed(ok, a=np.zeros((3, 4)), b=np.array(["x"]))
    arrays = check_npz(ok, 1000)
    assert arrays["a"][0] == (3, 4) and arrays["b"][0] == (1,)
    big = tmp_path / "big.npz"
    _npz_declaring(big, (200_000_000,))
    with pytest.raises(ValueError, match=r"big\.npz: arrays declare more than the 1000-byte "
                                         r"limit of a npz file \(array 'time': shape "
                                         r"\(200000000,\), 1600000000 bytes\)"):
        check_npz(big, 1000)
    objects = tmp_path / "objects.npz"
    np.savez(objects, a=np.array([{"x": 1}], dtype=object))
    with pytest.raises(ValueError, match="holds Python objects"):
        check_npz(objects)
    (tmp_path / "text.npz").write_text("not a zip")
    with pytest.raises(ValueError, match=r"text\.npz: not a readable npz file \(BadZipFile"):
        check_npz(tmp_path / "text.npz")


def test_private_resume_files_are_refused_unless_signed_by_this_user(tmp_path, monkeypatch):
    monkeypatch.setenv(signing.KEY_ENV, str(tmp_path / "mine.key"))
    path = tmp_path / "run" / "expert.zip"
    with signing.signed_write(path) as tmp:
        tmp.write_bytes(b"checkpoint 1")
    signing.check_signature(path)
    assert stat.S_IMODE(os.stat(tmp_path / "mine.key").st_mode) == 0o600
    with signing.signed_write(path) as tmp:  # rewritten: the new file is signed too
        tmp.write_bytes(b"checkpoint 2")
    signing.check_signature(path)
    path.write_bytes(b"edited")
    with pytest.raises(ValueError, match=r"expert\.zip: not signed by this user's key"):
        signing.check_signature(path)
    with signing.signed_write(path) as tmp:
        tmp.write_bytes(b"checkpoint 3")
    monkeypatch.setenv(signing.KEY_ENV, str(tmp_path / "someone_else.key"))
    with pytest.raises(ValueError, match="not signed by this user's key"):
        signing.check_signature(path)  # a folder copied from someone else
    (path.with_name("expert.zip.sig")).unlink()
    monkeypatch.setenv(signing.KEY_ENV, str(tmp_path / "mine.key"))
    with pytest.raises(ValueError, match="not signed"):
        signing.check_signature(path)


def test_a_kill_between_signature_and_file_leaves_a_file_that_verifies(tmp_path, monkeypatch):
    monkeypatch.setenv(signing.KEY_ENV, str(tmp_path / "mine.key"))
    path = tmp_path / "expert.zip"
    with signing.signed_write(path) as tmp:
        tmp.write_bytes(b"old")

    class Killed(BaseException):
        pass

    real_replace = os.replace

    def replace(src, dst):  # the signature is replaced, then the process dies
        if str(dst) == str(path):
            raise Killed
        real_replace(src, dst)

    monkeypatch.setattr(os, "replace", replace)
    with pytest.raises(Killed), signing.signed_write(path) as tmp:
        tmp.write_bytes(b"new")
    monkeypatch.setattr(os, "replace", real_replace)
    assert path.read_bytes() == b"old"
    signing.check_signature(path)
