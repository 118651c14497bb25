"""Batched observations and rewards: M matches in one NumPy pass equal each match alone.

``football_env.vector`` computes a thread's matches with ``build_batch`` / ``compute_batch``
on stacked ``MatchArrays``; the single env is the one-match case. Every match here has its
own pitch, state, goal flag, last toucher and final score, so a row reaching the wrong match
or player shows."""

from __future__ import annotations

import numpy as np
import pytest

from football_env.arrays import MatchArrays
from football_env.game import FootballGame


@pytest.fixture(scope="module", params=["humanoid", "boxhead"])
def games(request):
    template = FootballGame(team_size=2, walker=request.param)
    games = [template] + [template.replica() for _ in range(2)]
    for k, game in enumerate(games):
        game.reset(np.random.default_rng(k))
        rng = np.random.default_rng(10 + k)
        for _ in range(3 + 2 * k):  # different states (and pitches) per match
            game.step(rng.uniform(-1, 1, (game.scene.num_players, game.scene.num_actuators)))
    return games


def test_observations_of_several_matches_equal_each_match_alone(games):
    builder = games[0].observations
    batch = builder.build_batch(MatchArrays.of([g.scene.data for g in games]),
                                np.stack([g.observations.prev_action for g in games]),
                                [g.observations.arena_points() for g in games])
    assert list(batch) == list(builder.keys)
    for k, game in enumerate(games):
        alone = game.observations.build()
        for key, value in alone.items():
            np.testing.assert_array_equal(batch[key][k], value, err_msg=key)
    assert not np.array_equal(batch["opponent_goal_mid"][0], batch["opponent_goal_mid"][1])


def test_rewards_of_several_matches_equal_each_match_alone(games):
    goal = np.array([0, 1, -1])
    last_touch = np.array([-1, 0, 3])
    final = np.array([False, True, True])
    score = np.array([[0, 0], [2, 1], [0, 1]])
    batch = games[0].rewards.compute_batch(
        MatchArrays.of([g.scene.data for g in games]), goal, last_touch, final, score,
        [g.rewards.geometry() for g in games])
    for k, game in enumerate(games):
        alone = game.rewards.compute(int(goal[k]), int(last_touch[k]),
                                     score[k] if final[k] else None)
        assert alone.keys() == batch.keys()
        for name, value in alone.items():
            np.testing.assert_array_equal(batch[name][k], value, err_msg=name)
    np.testing.assert_array_equal(batch["match_result"], [[0, 0, 0, 0], [1, 1, -1, -1],
                                                          [-1, -1, 1, 1]])
    np.testing.assert_array_equal(batch["scoring"][1], [1, 1, 0, 0])
    assert batch["vel_ball_to_teammate_after_kick"][0].tolist() == [0, 0, 0, 0]  # no toucher
    assert np.count_nonzero(batch["vel_ball_to_teammate_after_kick"][1:, [1, 2]]) == 0


def test_one_match_reads_its_own_arrays_without_copies(games):
    data = games[0].scene.data
    arrays = MatchArrays.of([data])
    assert np.shares_memory(arrays.qpos, data.qpos) and arrays.qpos.shape == (1, data.qpos.size)
    stacked = MatchArrays.of([g.scene.data for g in games])
    assert not np.shares_memory(stacked.qpos, data.qpos) and len(stacked) == 3


def test_contact_bookkeeping_of_several_matches_equals_each_match_alone():
    """``events.end_steps`` (fallen flags) and ``balls_within_reach`` over M humanoid matches
    that are falling at different moments equal each match's own ``end_step`` / ``begin_step``."""
    from football_env.events import balls_within_reach, end_steps

    template = FootballGame(team_size=2)
    alone = [template] + [template.replica() for _ in range(2)]
    batched = [template.replica() for _ in range(3)]
    for k, (a, b) in enumerate(zip(alone, batched)):
        a.reset(np.random.default_rng(k))
        b.reset(np.random.default_rng(k))
    rng = np.random.default_rng(0)
    seen_fallen = 0
    for t in range(40):
        for k, (a, b) in enumerate(zip(alone, batched)):
            actions = rng.uniform(-1, 1, (4, 56)) * (k + 1) / 3  # falls at different times
            a.simulate(actions)
            b.simulate(actions.copy(), finish_contacts=False)
        end_steps([b.contacts for b in batched])
        for a, b in zip(alone, batched):
            np.testing.assert_array_equal(a.contacts.fallen, b.contacts.fallen, err_msg=str(t))
            np.testing.assert_array_equal(a.contacts._steps_clear, b.contacts._steps_clear)
            seen_fallen += int(a.contacts.fallen.sum())
        s = batched[0].scene
        reach = balls_within_reach(np.stack([g.scene.data.xpos[s.root_body] for g in batched]),
                                   np.stack([g.scene.ball_pos() for g in batched]))
        for g, near in zip(batched, reach):
            g.contacts.begin_step()
            assert g.contacts._ball_near == near
    assert seen_fallen > 0
