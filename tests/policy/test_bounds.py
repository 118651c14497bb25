"""A policy file's JSON cannot make the loader allocate: every size is bounded first (issue 34)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from baselines.policy import load_policy
from football_env.policies import shipped_policy_path

SHIPPED = shipped_policy_path("league_boxhead")  # a real (version 1) policy file to corrupt


def _crafted(tmp_path: Path, edit) -> Path:
    """A copy of the shipped policy whose JSON (file and header copy) ``edit`` changed."""
    from safetensors.numpy import load_file, save_file

    meta = json.loads(SHIPPED.read_text())
    edit(meta)
    text = json.dumps(meta)
    out = tmp_path / "crafted"
    save_file(load_file(str(SHIPPED.with_suffix(".safetensors"))),
              str(out.with_suffix(".safetensors")), metadata={"humanoid-football-policy": text})
    out.with_suffix(".json").write_text(text)
    return out.with_suffix(".json")


@pytest.mark.parametrize("field, edit, bound", [
    ("architecture.lstm_size", lambda m: m["architecture"].update(lstm_size=1e9), "[1, 8192]"),
    ("architecture.lstm_size", lambda m: m["architecture"].update(lstm_size=10**9), "[1, 8192]"),
    ("architecture.encoder_sizes[0]",
     lambda m: m["architecture"].update(encoder_sizes=[2**40, 64]), "[1, 8192]"),
    ("architecture.attention_heads",
     lambda m: m["architecture"].update(attention_heads=-3), "[1, 64]"),
    ("action_size", lambda m: m.update(action_size=1e12), "[1, 4096]"),
    ("architecture.observation_shapes['body_height'][0]",
     lambda m: m["architecture"]["observation_shapes"].update(body_height=[10**7]),
     "[0, 100000]"),
    ("tensors['mean.weight'][1]",
     lambda m: m["tensors"].update({"mean.weight": [3, 10**9]}), "[0, 100000]"),
])
def test_each_size_field_is_bounded_with_a_one_line_error(tmp_path, field, edit, bound):
    path = _crafted(tmp_path, edit)
    with pytest.raises(ValueError) as error:
        load_policy(path)
    message = str(error.value)
    assert "\n" not in message and "crafted" in message and field in message and bound in message


def test_the_tensor_table_as_a_whole_is_bounded(tmp_path):
    many = {f"t{i}": [8192, 8192] for i in range(5)}  # 5 x 64 M values > 2**28
    path = _crafted(tmp_path, lambda m: m["tensors"].update(many))
    with pytest.raises(ValueError, match=r"crafted.*more than 268435456 values"):
        load_policy(path)


def test_an_oversized_lstm_fails_cleanly_under_a_memory_limit(tmp_path):
    """``lstm_size: 1e9`` once allocated 3.7 GiB before dying with a raw MemoryError. Under a
    1 GiB address-space limit above what the process has mapped, the load must end with the
    one-line ValueError, not a MemoryError."""
    path = _crafted(tmp_path, lambda m: m["architecture"].update(lstm_size=10**9, use_lstm=True))
    code = f"""
import resource, sys
from baselines.policy import load_policy
used = sum(int(l.split()[1]) for l in open('/proc/self/status') if l.startswith('VmSize'))
limit = used * 1024 + 2**30  # what is mapped now, plus 1 GiB
resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
try:
    load_policy({str(path)!r})
except ValueError as error:
    print("ValueError:", error)
    sys.exit(0)
except MemoryError:
    print("MemoryError")
    sys.exit(3)
sys.exit(4)
"""
    env = {"PYTHONPATH": str(Path(__file__).resolve().parents[2]), "OPENBLAS_NUM_THREADS": "1",
           "OMP_NUM_THREADS": "1", "PATH": "/usr/bin:/bin"}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env=env, timeout=120)
    assert out.returncode == 0, out.stdout + out.stderr
    assert "architecture.lstm_size = 1000000000" in out.stdout


def test_version_1_files_still_load():
    policy = load_policy(SHIPPED)
    assert policy.metadata["version"] == 1 and policy.decoder_reference is None
    assert not policy.has_critic
