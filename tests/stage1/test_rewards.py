"""The CoMic reward: dm_control's value, maximal at a perfect match, decreasing with error."""

from __future__ import annotations

import numpy as np
import pytest
from dm_control.locomotion.tasks.reference_pose import rewards as dm_rewards

from baselines.stage1.rewards import COMIC_MAX, comic_reward, termination_error


def _features(rng, nb=30):
    q = rng.standard_normal((nb, 4))
    return {"center_of_mass": rng.standard_normal(3), "joints_velocity": rng.standard_normal(56),
            "appendages": rng.standard_normal((5, 3)), "body_quaternions": q,
            "joints": rng.standard_normal(56), "body_positions": rng.standard_normal((nb, 3))}


def test_perfect_match_is_maximal():
    f = _features(np.random.default_rng(0))
    err = termination_error(f, f)
    assert err == 0.0
    reward, channels = comic_reward(f, f, err)
    assert reward == pytest.approx(COMIC_MAX) and COMIC_MAX == pytest.approx(1.45)
    assert comic_reward(f, f, err, normalise=True)[0] == pytest.approx(1.0)
    assert set(channels) == set(dm_rewards.get_reward_channels("comic"))


def test_matches_dm_control():
    rng = np.random.default_rng(1)
    walker, ref = _features(rng), _features(rng)
    for k in walker:
        walker[k] = ref[k] + 0.05 * rng.standard_normal(ref[k].shape)
    err = termination_error(walker, ref)
    ours, channels = comic_reward(walker, ref, err, 0.3)
    theirs = dm_rewards.comic_reward_fn(
        termination_error=err, termination_error_threshold=0.3,
        walker_features={k: v.copy() for k, v in walker.items()},
        reference_features={k: v.copy() for k, v in ref.items()})
    assert ours == pytest.approx(theirs.reward)
    for k, v in theirs.reward_terms.items():
        assert channels[k] == pytest.approx(v)


def test_decreases_with_error():
    rng = np.random.default_rng(2)
    ref = _features(rng)
    noise = {k: rng.standard_normal(v.shape) for k, v in ref.items()}
    values = []
    for scale in (0.0, 0.01, 0.05, 0.1, 0.2):
        walker = {k: ref[k] + scale * noise[k] for k in ref}
        values.append(comic_reward(walker, ref, termination_error(walker, ref))[0])
    assert all(a > b for a, b in zip(values, values[1:]))
