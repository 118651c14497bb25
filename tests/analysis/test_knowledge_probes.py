"""Knowledge probes, unit selectivity and t-SNE on small problems with a planted answer."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("sklearn")

from baselines.analysis.knowledge import (  # noqa: E402
    knowledge_probes,
    stack_frames,
    stars,
)
from baselines.analysis.selectivity import unit_selectivity  # noqa: E402

PLANTED = 5


def _planted(n: int = 300, seed: int = 0):
    """Raw observations independent of the feature; the feature sits in one core unit."""
    rng = np.random.default_rng(seed)
    y = rng.random(n) < 0.35
    raw = rng.standard_normal((n, 20))
    core = 0.5 * rng.standard_normal((n, 12))
    core[:, PLANTED] = np.where(y, 1.0, -1.0) + 0.3 * rng.standard_normal(n)
    return raw, core, y


def test_a_feature_planted_in_one_unit_is_found_by_the_lstm_probes_not_the_raw_probe():
    raw, core, y = _planted()
    row = knowledge_probes(raw, core, {"agent_on_ground": y}, repeats=2,
                           show_progress=False)["agent_on_ground"]
    assert row["lr_core"]["mean"] > 0.95 and row["mlp_core"]["mean"] > 0.9
    assert row["lr_raw"]["mean"] < 0.62
    assert row["p_raw_vs_core"] < 1e-3
    assert len(row["lr_core"]["scores"]) == 3 * 2


def test_selectivity_names_the_planted_unit_and_its_rule():
    raw, core, y = _planted()
    best = unit_selectivity(core, y, top=3)
    assert best[0].unit == PLANTED and best[0].accuracy > 0.95 and best[0].above
    assert best[1].accuracy < 0.8
    flipped = unit_selectivity(-core, y, top=1)[0]
    assert flipped.unit == PLANTED and not flipped.above
    with pytest.raises(ValueError, match="constant"):
        unit_selectivity(core, np.zeros(len(y), bool))


def test_rare_features_are_skipped_with_a_reason():
    raw, core, y = _planted(60)
    rare = np.zeros(60, bool)
    rare[:2] = True
    row = knowledge_probes(raw, core, {"shooting": rare}, mlp=False,
                           show_progress=False)["shooting"]
    assert "skipped" in row and row["positives"] == 2


def test_stack_frames_concatenates_the_last_five_frames_oldest_first():
    obs = np.arange(7, dtype=float)[:, None, None] * np.ones((7, 2, 3))  # (T, P, F)
    out = stack_frames(obs, 5)
    assert out.shape == (7, 2, 15)
    np.testing.assert_array_equal(out[6, 0, ::3], [2, 3, 4, 5, 6])
    np.testing.assert_array_equal(out[1, 1, ::3], [0, 0, 0, 0, 1])  # padded with frame 0


def test_significance_marks_follow_the_papers_table():
    assert [stars(p) for p in (1e-4, 5e-3, 0.03, 0.07, 0.5)] == ["***", "**", "*", ".", ""]


def test_the_knowledge_report_finds_a_game_feature_planted_in_one_unit(tmp_path):
    """Whole pipeline (features from a recording, dataset, probes, selectivity, report):
    the players wander at random, raw observations are noise, one core unit carries
    'agent in away half'."""
    import json

    from baselines.analysis.knowledge import analyse
    from baselines.analysis.rollout import Rollout
    from tests.analysis.staging import Stage

    rng = np.random.default_rng(1)
    t = 240
    stage = Stage(t)
    stage.player_pos[:, :, 0] = rng.uniform(-18.0, 18.0, (t, 4))
    rec = stage.build()
    away_half = rec.player_pos[:, :2, 0] > 0  # (T, 2) for the home players
    core = 0.5 * rng.standard_normal((t, 2, 8))
    core[:, :, PLANTED] = np.where(away_half, 1.0, -1.0) + 0.2 * rng.standard_normal((t, 2))
    zeros = np.zeros((t, 2, 3))
    rollout = Rollout(rec, (0, 1), rng.standard_normal((t, 2, 6)), zeros, zeros + 1.0, core,
                      None)
    analyse([rollout], tmp_path, horizons=(), features=["agent_in_away_half"], mlp=False,
            tsne_samples=0, show_progress=False)
    data = json.loads((tmp_path / "knowledge.json").read_text())
    row = data["probes"]["agent_in_away_half"]
    assert row["lr_core"]["mean"] > 0.95 and row["lr_raw"]["mean"] < 0.65
    assert data["selectivity"]["agent_in_away_half"]["unit"] == PLANTED
    assert "Agent in away half" in (tmp_path / "knowledge.md").read_text()
