"""End-to-end CLI run (slow: a couple of thousand Pendulum steps)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from baselines.mpo.cli import main


@pytest.mark.slow
def test_cli_smoke_writes_checkpoint_and_resumes(tmp_path: Path) -> None:
    args = ["--smoke", "--no-progress", "--checkpoint-dir", str(tmp_path), "--lstm"]
    assert np.isfinite(main(args))
    assert (tmp_path / "checkpoint.pt").exists()
    assert np.isfinite(main(args))  # Resumes at 2000 steps: nothing left to do, still evaluates.


def test_cli_saves_a_checkpoint_by_default_and_says_where(tmp_path, monkeypatch, capsys):
    """Without --checkpoint-dir the run still saves (runs/mpo/ENV-seedSEED); training itself
    is stubbed out (the slow test above trains), and so is the policy export (baselines.policy
    is tested on its own)."""
    import sys

    from baselines.mpo import train

    monkeypatch.setitem(sys.modules, "baselines.policy", None)  # checkpoint only
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(train.Trainer, "train", lambda self, steps, progress=True: self.history)
    monkeypatch.setattr(train.Trainer, "evaluate", lambda self, episodes: 0.0)
    main(["--smoke", "--no-progress", "--seed", "3"])
    assert (tmp_path / "runs" / "mpo" / "Pendulum-v1-seed3" / "checkpoint.pt").stat().st_size > 0
    assert "checkpoint runs/mpo/Pendulum-v1-seed3/checkpoint.pt" in capsys.readouterr().out


def test_cli_help_names_the_command_and_every_default(capsys):
    with pytest.raises(SystemExit):
        main(["--help"])
    text = capsys.readouterr().out
    assert text.startswith("usage: python -m baselines.mpo")
    assert "(default: 30000)" in text and "(default: Pendulum-v1)" in text


def test_cli_every_option_is_described():
    from baselines.mpo.cli import _parser

    actions = [a for a in _parser("Pendulum-v1")._actions if a.option_strings]
    undescribed = [a.option_strings[-1] for a in actions if not (a.help or "").strip()]
    assert not undescribed and any("--replay-ratio" in a.option_strings for a in actions)


def test_cli_replay_ratio_and_loop_reach_the_config(tmp_path, monkeypatch):
    import sys

    from baselines.mpo import train

    configs = []
    monkeypatch.setitem(sys.modules, "baselines.policy", None)
    monkeypatch.setattr(train.Trainer, "train",
                        lambda self, steps, progress=True: configs.append(self.config)
                        or self.history)
    monkeypatch.setattr(train.Trainer, "evaluate", lambda self, episodes: 0.0)
    common = ["--no-progress", "--checkpoint-dir", str(tmp_path), "--steps", "10"]
    main([*common, "--replay-ratio", "40", "--loop", "parallel"])
    main([*common, "--replay-ratio", "40", "--loop", "sync", "--learner-threads", "2"])
    assert [(c.replay_ratio, c.parallel, c.learner_threads) for c in configs] == [
        (40.0, True, None), (40.0, False, 2)]
    with pytest.raises(ValueError, match="--learner-threads must be at least 1, got 0"):
        main([*common, "--learner-threads", "0"])
