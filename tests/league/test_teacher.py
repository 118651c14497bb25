"""A scripted bot distilled into a teacher prior, loaded by Stage 3 as ``regularise_to``."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from baselines.stage2.config import DistillConfig
from baselines.stage3.config import tiny
from baselines.stage3.teacher import collect_teacher, distill_teacher, teacher_of
from baselines.stage3.train import Stage3Run


def _config(**kw):
    base = dict(population=2, train_time_limit=1.5, eval_time_limit=0.3, eval_matches=2,
                max_env_steps=60, minutes=30.0, eval_every_steps=10**6, eligible_steps=50)
    base.update(kw)
    return tiny(**base)


@pytest.fixture(scope="module")
def teacher_file(tmp_path_factory):
    torch.set_num_threads(1)
    out = tmp_path_factory.mktemp("teacher") / "shooter"
    distill_teacher("chaser_shooter", out, _config(), ("random",), matches=4, std=0.3,
                    distill_config=DistillConfig(steps=300, seeds=(0,), lr=3e-3))
    return out


def test_teacher_states_record_the_bot_action_as_target():
    from football_env import bots

    data = collect_teacher("chaser_shooter", ("random",), _config(), matches=2, std=0.3)
    assert len(data) == 2 * 50 and np.all(data.std == np.float32(0.3))
    # DAgger: another policy acts (here random), the teacher only labels its states.
    dagger = collect_teacher("chaser_shooter", ("random",), _config(), matches=2, std=0.3,
                             actor="random")
    assert len(dagger) == len(data)
    assert not np.allclose(dagger.observations["ball_ego_position"][-1],
                           data.observations["ball_ego_position"][-1])
    bot = bots.make_bot("chaser_shooter")
    for sample in (data, dagger):  # the target is the bot's action on the recorded state
        for i in (0, 37, 99):
            obs = {k: v[i] for k, v in sample.observations.items()}
            np.testing.assert_allclose(sample.mean[i], bot(obs), atol=1e-6)


def test_the_distilled_prior_follows_its_teacher(teacher_file):
    """The exported file's mean reproduces the bot's action on the states it was distilled
    from (collection is deterministic per seed) far better than a constant action does."""
    from baselines.policy import load_policy

    prior = load_policy(teacher_file)
    assert prior.metadata["role"] == "teacher_prior" and teacher_of(teacher_file) == \
        "chaser_shooter"
    assert teacher_of(None) is None
    data = collect_teacher("chaser_shooter", ("random",), _config(), matches=4, std=0.3)
    assert len(data) == prior.metadata["distillation_states"]
    rows = [{k: v[i] for k, v in data.observations.items()} for i in range(len(data))]
    predicted = np.stack([prior(o) for o in rows])
    error = np.mean((predicted - np.clip(data.mean, -1, 1)) ** 2)
    baseline = np.mean((data.mean - data.mean.mean(axis=0)) ** 2)
    assert error < 0.2 * baseline


def test_stage3_regularises_toward_a_teacher_and_holds_it_out(teacher_file, tmp_path):
    cfg = _config(regularise_to=str(teacher_file), prior_lambda_range=(0.1, 0.3))
    specs = {s.name: s for s in cfg.pbt().specs}
    assert (specs["lambda"].init_low, specs["lambda"].init_high) == (0.1, 0.3)
    run = Stage3Run(cfg, tmp_path, show_progress=False)
    assert "random" in run.pool and "chaser_shooter" not in run.pool
    assert len(run.agents[0].learner.priors) == 1
    run.close()
    with pytest.raises(ValueError, match="held out"):
        _config(regularise_to=str(teacher_file), evaluators=("chaser_shooter",))
    with pytest.raises(ValueError, match="prior_lambda_range"):
        tiny(prior_lambda_range=(1.0, 0.1))
