"""Pitch control and OBSO against the model equations and hand-computed values."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.stats import multivariate_normal

from baselines.analysis import obso
from baselines.analysis.geometry import pitch_grid
from baselines.analysis.pitch_control import (
    MotionParams,
    intercept_times,
    player_pitch_control,
    reach_probability,
)
from tests.analysis.staging import Stage

PARAMS = MotionParams(player_speed=3.0, ball_speed=8.0)


def hand_ppcf(pos, vel, ball, target, params, ball_speed):
    """Integrate dP_j/dT = (1 - sum P) f_j(T) lambda_j from the ball's arrival with scipy."""
    pos, vel = np.asarray(pos, float), np.asarray(vel, float)
    tau = np.array([params.reaction_time + np.linalg.norm(
        target - (p + v * params.reaction_time)) / params.player_speed
        for p, v in zip(pos, vel, strict=True)])
    arrival = np.linalg.norm(np.subtract(target, ball)) / ball_speed

    def rhs(t, p):
        f = 1 / (1 + np.exp(-np.pi / np.sqrt(3) / params.tti_sigma * (t - tau)))
        return (1 - p.sum()) * f * params.control_rate

    sol = solve_ivp(rhs, (arrival, arrival + 60), np.zeros(len(pos)), rtol=1e-9, atol=1e-11)
    return sol.y[:, -1]


def test_intercept_time_simple_motion_model() -> None:
    # moves 1 m/s along +x during the 0.5 s reaction, then runs 5.5 m at 3 m/s
    tau = intercept_times(np.array([[0.0, 0.0]]), np.array([[1.0, 0.0]]),
                          np.array([[6.0, 0.0]]), np.array([3.0]), 0.5)
    assert tau[0, 0] == pytest.approx(0.5 + 5.5 / 3.0)
    assert reach_probability(tau[0, 0], tau, 0.45)[0, 0] == pytest.approx(0.5)


def test_pitch_control_matches_hand_integration() -> None:
    pos = np.array([[-3.0, 2.0], [4.0, -1.0], [6.0, 5.0]])
    vel = np.array([[1.0, 0.0], [0.0, 0.5], [-1.0, -1.0]])
    ball = np.array([-5.0, 0.0])
    for target in ([2.0, 1.0], [10.0, -6.0], [-12.0, 8.0]):
        got = player_pitch_control(pos, vel, ball, np.array([target]), [PARAMS] * 3, 8.0,
                                   dt=0.01, tolerance=1e-6)[:, 0]
        np.testing.assert_allclose(got, hand_ppcf(pos, vel, ball, target, PARAMS, 8.0),
                                   atol=2e-3)


def test_pitch_control_sums_to_one_and_is_symmetric() -> None:
    grid = pitch_grid(40.0, 30.0, 24)
    pos = np.array([[-8.0, 3.0], [8.0, -3.0]])
    control = player_pitch_control(pos, np.zeros((2, 2)), np.zeros(2), grid.points,
                                   [PARAMS] * 2, 8.0)
    total = control.sum(0)
    assert np.all(total <= 1 + 1e-12) and np.all(total >= 1 - 1e-3)
    mirrored = grid.as_image(control[1])[::-1, ::-1]  # point reflection through the centre
    np.testing.assert_allclose(grid.as_image(control[0]), mirrored, atol=1e-9)


def test_transition_density_normalises_over_pitch() -> None:
    grid = pitch_grid(40.0, 30.0, 32)
    model = obso.TransitionModel(mean=np.array([4.0, 0.0]), cov=np.diag([50.0, 30.0]))
    control = np.linspace(0, 1, len(grid.points))
    dens = model.density(np.array([1.0, 2.0]), -1.0, grid.points, control, control, grid)
    assert dens.sum() * grid.cell_area == pytest.approx(1.0)
    # away attacks -x, so the forward mean shifts the mode towards -x of the ball
    uncontrolled = model.density(np.array([1.0, 2.0]), -1.0, grid.points,
                                 np.ones(len(grid.points)), np.ones(len(grid.points)), grid)
    mode = grid.points[np.argmax(uncontrolled)]
    assert mode[0] < 1.0


def test_score_model_is_empirical_with_shrinkage() -> None:
    dists = np.array([1.0, 1.5, 2.0, 30.0])
    model = obso.fit_score_model(dists, np.array([True, True, False, False]))
    prior = obso.prior_score(np.array([1.25]))[0]
    k = obso.PRIOR_STRENGTH
    assert model(np.array([1.0]))[0] == pytest.approx((2 + k * prior) / (3 + k))
    many = obso.fit_score_model(np.full(10000, 1.0), np.arange(10000) % 4 == 0)
    assert many(np.array([1.2]))[0] == pytest.approx(0.25, abs=1e-3)


def long_pass_stage() -> Stage:
    stage = Stage(121)
    stage.ball_pos[:, :2] = [-10.0, 0.0]
    stage.kick(0, 10, (8.0, 4.0), 60)  # 18.4 m from home_0 to home_1
    stage.player_pos[:, 1, :2] = [6.0, 5.0]
    stage.receive(1, 60)
    return stage


def test_fitting_uses_recorded_speeds() -> None:
    rec = long_pass_stage().build()
    model = obso.fit_team_model([(rec, 0)], "home")
    ball_speed = np.hypot(18.0, 4.0) / (50 * rec.control_timestep)
    assert model.motion.ball_speed == pytest.approx(ball_speed, rel=1e-5)
    assert model.motion.player_speed == pytest.approx(0.1)  # still players, floored
    assert model.n_passes == 1 and model.n_transitions == 1
    k = obso.PRIOR_STRENGTH
    np.testing.assert_allclose(model.transition.mean, np.array([18.0, 4.0]) / (1 + k))
    away = obso.fit_team_model([(rec, 1)], "away")
    assert away.n_passes == 0 and away.motion.ball_speed == obso.DEFAULT_BALL_SPEED


def test_obso_point_matches_hand_computation() -> None:
    stage = long_pass_stage()
    stage.player_vel[:, :, :2] = [[0.5, 0.0], [1.0, 0.5], [-0.5, 0.0], [0.0, -1.0]]
    rec = stage.build()
    models = {k: obso.TeamModel(
        label=str(k), motion=MotionParams(player_speed=2.5, ball_speed=7.0),
        transition=obso.TransitionModel(mean=np.array([3.0, 0.0]), cov=np.diag([60.0, 40.0])),
        score=obso.fit_score_model(np.array([2.0, 20.0]), np.array([True, False])))
        for k in range(2)}
    step, point = 10, np.array([5.0, 3.0])
    field = obso.obso_field(rec, step, 0, models, point[None], nx=32)
    grid = field.grid
    assert field.transition.sum() * grid.cell_area == pytest.approx(1.0)
    assert np.all(field.team_control <= 1 + 1e-12)

    pos, vel = rec.player_pos[step, :, :2], rec.player_vel[step, :, :2]
    ball = rec.ball_pos[step, :2]
    ppcf = hand_ppcf(pos, vel, ball, point, models[0].motion, 7.0)
    control = ppcf[:2].sum()
    gauss = multivariate_normal([3.0, 0.0], np.diag([60.0, 40.0]))
    norm = (gauss.pdf(grid.points - ball) * field.team_control).sum() * grid.cell_area
    transition = gauss.pdf(point - ball) * control / norm
    score = models[0].score(np.array([np.linalg.norm(point - [20.0, 0.0])]))[0]
    assert field.point_values[1, 0] == pytest.approx(ppcf[1] * transition * score, rel=1e-2)
    assert field.total(1) == pytest.approx(
        (field.ppcf[1] * field.transition * field.score).sum() * grid.cell_area)
    assert 0.0 < field.total(1) < 1.0


def test_receiver_obso_only_for_long_passes() -> None:
    rec = long_pass_stage().build()
    models = obso.fit_models([rec])
    (value,) = obso.pass_obso(rec, obso.models_for(rec, models))
    assert value.transition.range > 15.0 and value.receiver_obso > 0.0
    r = obso.receiver_obso(rec, models)
    assert r[0] == pytest.approx(value.receiver_obso) and np.isnan(r[1])
    assert obso.pass_obso(rec, obso.models_for(rec, models), min_range=20.0) == []


def test_slow_players_still_reach_full_control() -> None:
    slow = MotionParams(player_speed=0.3)
    targets = np.array([[30.0, 0.0], [-30.0, 10.0]])
    control = player_pitch_control(np.zeros((2, 2)), np.zeros((2, 2)), np.zeros(2), targets,
                                   [slow, slow], 6.0)
    np.testing.assert_allclose(control.sum(0), 1.0, atol=1e-3)
    np.testing.assert_allclose(control, 0.5, atol=1e-3)  # two identical players share
