"""``--backend ray``: the same orchestrator with Ray actors; a killed match worker is replaced."""

from __future__ import annotations

import pytest

from baselines.stage3.config import tiny

ray = pytest.importorskip("ray")


@pytest.mark.slow  # a local Ray instance takes ~10-30 s to start
def test_killed_workers_and_learners_are_replaced_and_the_run_goes_on(tmp_path):
    from baselines.stage3.train import Stage3Run

    cfg = tiny(population=2, train_time_limit=0.45, eval_time_limit=0.3, eval_matches=2,
               max_env_steps=300, minutes=30.0, eval_every_steps=10**6, eligible_steps=60)
    run = Stage3Run(cfg, tmp_path, backend="ray", num_workers=2, show_progress=False)
    killed = []

    def kill(r):
        if r.counters["rounds"] == 1:
            killed.append(r.workers[0])
            ray.kill(r.workers[0])  # a match worker dies mid-run
        if r.counters["rounds"] == 2:
            killed.append(r.agents[1])
            ray.kill(r.agents[1])  # a learner dies mid-run (after a checkpoint)

    run.on_round = kill
    try:
        summary = run.run()
    finally:
        run.close()
    assert len(killed) == 2 and summary["workers_replaced"] >= 1
    assert summary["learners_replaced"] == 1
    assert summary["env_steps"] >= 300 and summary["matches"] >= 4
    assert (tmp_path / "elo.csv").exists()
