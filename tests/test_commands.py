"""Commands end in one line, not a traceback: usage errors, missing extras; progress bars stay
whole lines in logs."""

from __future__ import annotations

import io
import subprocess
import sys

import pytest

from baselines.common.commands import one_line_errors
from baselines.common.extras import MissingExtra, require
from baselines.common.progress import progress, say

BOTH_FORMS = ('pip install "humanoid-football[npmp]"', 'pip install -e ".[npmp]"')


@pytest.mark.parametrize("bad, reason", [
    (["--home", "foo"], "unknown policy 'foo'"),
    (["--walker", "humanoid", "--home", "chaser"], "is a scripted BoxHead bot"),
])
def test_record_usage_errors_are_one_line(bad, reason, tmp_path, capsys):
    from baselines.analysis.cli import main

    with pytest.raises(SystemExit) as exit_:
        main(["record", "--out", str(tmp_path / "x.npz"), "--time-limit", "0.03", *bad])
    assert exit_.value.code == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("python -m baselines.analysis record: error:")
    assert reason in lines[0]
    assert not (tmp_path / "x.npz").exists()


def test_a_missing_extra_names_it_in_both_install_forms(monkeypatch):
    monkeypatch.setitem(sys.modules, "safetensors", None)  # import fails as if not installed
    with pytest.raises(MissingExtra) as error:
        require("safetensors", "to load policy files")
    message = str(error.value)
    assert "'safetensors' is needed to load policy files" in message
    assert all(form in message for form in BOTH_FORMS) and "\n" not in message
    with pytest.raises(SystemExit) as exit_:
        with one_line_errors("python -m football_env"):
            require("safetensors", "to load policy files")
    assert str(exit_.value.code).startswith("python -m football_env: 'safetensors' is needed")
    with pytest.raises(SystemExit, match=r'humanoid-football\[train\]'):  # a bare import error
        with one_line_errors("examples/x.py"):
            raise ModuleNotFoundError("No module named 'torch'", name="torch")
    with pytest.raises(ModuleNotFoundError, match="no_such_module"):  # not an extra's: as is
        with one_line_errors("examples/x.py"):
            raise ModuleNotFoundError("No module named 'no_such_module'", name="no_such_module")


def test_torch_commands_without_torch_print_help_or_one_line():
    """``baselines.mpo`` imports without torch (its names load on first use), so ``--help``
    works and training says which extra to install."""
    run = ("import runpy, sys\n"
           "sys.modules['torch'] = None\n"
           "sys.argv = ['python -m baselines.mpo', *sys.argv[1:]]\n"
           "runpy.run_module('baselines.mpo', run_name='__main__', alter_sys=True)\n")
    helped = subprocess.run([sys.executable, "-c", run, "--help"], capture_output=True,
                            text=True, timeout=120)
    assert helped.returncode == 0 and "--steps" in helped.stdout, helped.stderr[-2000:]
    trained = subprocess.run([sys.executable, "-c", run, "--smoke"], capture_output=True,
                             text=True, timeout=120)
    assert trained.returncode == 1 and trained.stderr.strip().splitlines() == [
        "python -m baselines.mpo: 'torch' is needed to train MPO; install the train extra: "
        'pip install "humanoid-football[train]" (from a checkout: pip install -e ".[train]")']


def test_progress_in_a_log_prints_whole_lines_and_messages_stay_apart(capsys, monkeypatch):
    monkeypatch.delenv("HUMANOID_FOOTBALL_PROGRESS", raising=False)
    log = io.StringIO()  # not a terminal
    bar = progress(total=500, desc="playing", unit="step", file=log)
    for step in range(500):
        bar.update(1)
        bar.set_postfix(loss=f"{1 / (step + 1):.3f}")  # redraws at every call in tqdm
        if step == 250:
            say("goal       7.5 s  home (home_0)  1-0")
    bar.close()
    lines = log.getvalue().splitlines()
    assert "\r" not in log.getvalue() and log.getvalue().endswith("\n")
    # a line at the start and one at the end: redraws come every LOG_REFRESH_SECONDS only
    assert 2 <= len(lines) <= 3 and lines[-1].startswith("playing: 100%"), lines
    assert capsys.readouterr().out == "goal       7.5 s  home (home_0)  1-0\n"


def test_bad_input_ends_a_command_in_one_line_with_argparses_status(capsys, monkeypatch):
    monkeypatch.delenv("HUMANOID_FOOTBALL_TRACEBACK", raising=False)
    with pytest.raises(SystemExit) as exit_:
        with one_line_errors("python -m baselines.stage3"):
            raise ValueError("runs/x/league.json: not a readable Stage 3 state\n(truncated)")
    assert exit_.value.code == 2
    assert capsys.readouterr().err.splitlines() == [
        "python -m baselines.stage3: error: runs/x/league.json: not a readable Stage 3 state "
        "(truncated)"]
    monkeypatch.setenv("HUMANOID_FOOTBALL_TRACEBACK", "1")  # the traceback, for bug reports
    with pytest.raises(ValueError, match="kept"):
        with one_line_errors("python -m baselines.stage3"):
            raise ValueError("kept")


def test_a_crafted_workdir_stops_the_resume_command_in_one_line(tmp_path):
    """A Stage 3 workdir from someone else with a config that is not JSON: the command says
    which file and what is wrong, in one line, and writes nothing."""
    (tmp_path / "league.json").write_text('{"agent_files": [')
    (tmp_path / "config.json").write_text("population: 1e6")
    before = {p: p.read_bytes() for p in tmp_path.iterdir()}
    done = subprocess.run([sys.executable, "-m", "baselines.stage3", "--workdir", str(tmp_path),
                           "--resume"], capture_output=True, text=True, timeout=300)
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 2 and len(lines) == 1, done.stderr[-2000:]
    assert lines[0].startswith("python -m baselines.stage3: error: ")
    assert str(tmp_path / "config.json") in lines[0]
    assert {p: p.read_bytes() for p in tmp_path.iterdir()} == before
