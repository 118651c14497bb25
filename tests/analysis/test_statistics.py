"""Behaviour statistics on staged recordings with known answers."""

import numpy as np
import pytest

from baselines.analysis import events
from baselines.analysis import statistics as st
from tests.analysis.staging import Stage

HOME, AWAY = 0, 1


def staged_pass(distance: float, receiver: int = 1) -> Stage:
    stage = Stage(101)
    stage.kick(0, 10, (distance, 0.0), 50)
    stage.receive(receiver, 50)
    return stage


def test_twelve_metre_pass_counts_as_long_pass() -> None:
    rec = staged_pass(12.0).build()
    (tr,) = events.transitions(rec)
    assert tr.is_pass and tr.range == pytest.approx(12.0)
    assert st.pass_range(rec)[HOME] == 1.0
    assert st.pass_frequency(rec)[HOME] == 0.5  # 1 pass >= 5 m out of 2 touches
    assert st.passes_10m(rec)[HOME] == pytest.approx(90.0 / rec.duration)
    assert np.isnan(st.pass_frequency(rec)[AWAY])  # away never touched the ball
    assert st.passes_10m(rec)[AWAY] == 0.0


def test_short_pass_is_a_pass_but_not_long() -> None:
    rec = staged_pass(4.0).build()
    assert st.pass_range(rec)[HOME] == 0.0
    assert st.pass_frequency(rec)[HOME] == 0.0  # a pass, but under 5 m


def test_interception() -> None:
    rec = staged_pass(8.0, receiver=2).build()
    assert events.passes(rec) == []
    assert [tr.second.player for tr in events.interceptions(rec, AWAY)] == [2]
    per90 = 90.0 / rec.duration
    np.testing.assert_allclose(st.net_interceptions(rec), [-per90, per90])
    np.testing.assert_allclose(st.interceptions_by_opponent(rec), [per90, 0.0])
    np.testing.assert_allclose(st.possession(rec), [40 / 100, 51 / 100])


def test_goal_separates_touches() -> None:
    stage = staged_pass(12.0)
    stage.goal[30] = 1
    rec = stage.build()
    assert events.transitions(rec) == ()
    assert [t.player for t in events.scoring_touches(rec)] == [0]


def test_own_goal_is_not_a_scoring_touch() -> None:
    stage = staged_pass(12.0)
    stage.goal[30] = -1
    assert events.scoring_touches(stage.build()) == []


def test_dribble_is_one_touch_and_no_transition() -> None:
    stage = Stage(60)
    stage.touch[5:9, 0] = True  # one continuous contact
    stage.touch[20, 0] = True  # a second touch by the same player
    rec = stage.build()
    assert [(t.start, t.end) for t in events.touches(rec)] == [(5, 8), (20, 20)]
    assert events.transitions(rec) == ()


def test_crowding_close_to_ball_and_division_of_labour() -> None:
    stage = Stage(101)
    stage.player_pos[:, 0, :2] = [1.0, 0.0]
    stage.player_pos[1:51, 1, :2] = [0.0, 1.5]  # teammate crowds for 50 of 100 steps
    rec = stage.build()
    assert st.close_to_ball(rec)[HOME] == 1.0
    assert st.ball_crowding(rec)[HOME] == 0.5
    assert st.division_of_labour(rec)[HOME] == 0.5
    assert np.isnan(st.division_of_labour(rec)[AWAY])  # away never close to the ball
    assert st.ball_control(rec)[HOME] == 1.0


def test_fall_and_recovery() -> None:
    stage = Stage(101)
    stage.fallen[10:31, 0] = True  # recovers
    stage.fallen[80:, 1] = True  # still down when the episode ends
    stage.fallen[40:51, 2] = True  # cut short by a goal: censored
    stage.goal[45] = -1
    rec = stage.build()
    gu = st.getting_up(rec)
    assert gu[HOME] == 0.5
    assert np.isnan(gu[AWAY])
    np.testing.assert_allclose(st.upright(rec), [1 - (21 + 21) / 200, 1 - 11 / 200])


def test_territory_symmetric_layout_is_half() -> None:
    rec = Stage(11).build()  # mirror-symmetric start positions
    np.testing.assert_allclose(st.territory(rec), [0.5, 0.5])


def test_territory_known_boundary() -> None:
    stage = Stage(11, team_size=1)
    stage.player_pos[:, 0, :2] = [-10.0, 0.0]
    stage.player_pos[:, 1, :2] = [0.0, 0.0]  # bisector at x = -5 on a 40 m pitch
    np.testing.assert_allclose(st.territory(stage.build()), [15 / 40, 25 / 40])


def test_speed_and_spread() -> None:
    stage = Stage(11)
    stage.player_vel[:, :2, :2] = [3.0, 4.0]
    stage.player_vel[:, :2, 2] = 7.0  # vertical motion does not count
    rec = stage.build()
    np.testing.assert_allclose(st.speed(rec), [5.0, 0.0])
    np.testing.assert_allclose(st.teammates_spread_out(rec), [1.0, 1.0])
    stage.player_pos[:, 3, :2] = stage.player_pos[:, 2, :2] + [3.0, 0.0]
    assert st.teammates_spread_out(stage.build())[AWAY] == 0.0


def test_touch_in_goal_step_belongs_to_the_old_segment() -> None:
    # home_0 passes to home_1, who scores in the very step of their touch; the env shows the
    # kickoff state in the goal row, so the reception is read from the row before
    stage = staged_pass(12.0)
    stage.ball_pos[50:, :2] = 0.0  # kickoff position in the goal row
    stage.goal[50] = 1
    rec = stage.build()
    (tr,) = events.transitions(rec)
    assert tr.range == pytest.approx(12.0 * 39 / 40)
    assert [t.player for t in events.scoring_touches(rec)] == [1]


def test_ball_to_goal_velocity_is_positive_for_the_attacking_team() -> None:
    stage = Stage(101)  # pitch 40 m long: home attacks the goal at x = +20
    stage.kick(0, 0, (10.0, 0.0), 100)  # along the axis toward the home team's target
    rec = stage.build()
    speed = 10.0 / (100 * stage.dt)
    np.testing.assert_allclose(st.ball_to_goal_velocity(rec), [speed, -speed])
    still = Stage(50).build()
    np.testing.assert_allclose(st.ball_to_goal_velocity(still), [0.0, 0.0])
