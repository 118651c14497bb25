"""Fidelity against dm_control's soccer, the paper's released environment."""

import numpy as np
import pytest
from dm_control.locomotion import soccer

import football_env
from football_env import constants
from football_env.reference import dm_control_soccer
from football_env.rewards import channels_in

SIZE = (15.0, 11.0)


@pytest.mark.parametrize("version", ["2019", "2020"])
def test_same_state_and_actions_give_dm_controls_trajectory(version):
    """Bitwise-equal trajectories are expected: the same MJCF entities, the same
    substep order (step2 then step1); only static wall bodies are regrouped. The
    tolerance 1e-9 leaves room for contact-ordering round-off only."""
    import mujoco

    reference = dm_control_soccer(version, half_size=SIZE)
    reference.reset()
    physics = reference.physics
    ours = football_env.parallel_env(walker_version=version, pitch_half_size=SIZE,
                                     arena_frame="dm_control", others_end_effectors=True)
    ours.reset(seed=0)
    data = ours.game.scene.data
    data.qpos[:], data.qvel[:], data.act[:] = physics.data.qpos, physics.data.qvel, physics.data.act
    mujoco.mj_forward(ours.game.scene.model, data)
    rng = np.random.default_rng(0)
    for _ in range(20):
        actions = rng.uniform(-1, 1, (4, 56))
        reference.step(list(actions))
        _, _, _, _, infos = ours.step(dict(zip(ours.agents, actions)))
    np.testing.assert_allclose(data.qpos, physics.data.qpos, atol=1e-9)
    np.testing.assert_allclose(data.qvel, physics.data.qvel, atol=1e-7)
    # observations equal dm_control's observables (float32 against float64)
    ours_obs = ours.game.observe()
    theirs = reference._observation_updater.get_observation()
    for player in range(4):
        for key in ours_obs:
            if key in theirs[player]:
                np.testing.assert_allclose(ours_obs[key][player], np.ravel(theirs[player][key]),
                                           rtol=1e-5, atol=1e-5, err_msg=key)
        for key, prefix in (("teammates", "teammate"), ("opponents", "opponent")):
            for row, values in enumerate(ours_obs[key][player]):
                features = ("ego_position", "ego_linear_velocity", "ego_orientation",
                            "ego_end_effectors_pos", "end_effectors_pos")  # the last: opt-in
                expected = np.concatenate(
                    [np.ravel(theirs[player][f"{prefix}_{row}_{f}"]) for f in features])
                np.testing.assert_allclose(values, expected, rtol=1e-5, atol=1e-5)
        # shaping channels equal dm_control's statistics observables
        channels = channels_in(infos[ours.possible_agents[player]])
        for ours_key, their_key in (("velocity_player_to_ball", "stats_vel_to_ball"),
                                    ("closest_velocity_to_ball", "stats_closest_vel_to_ball"),
                                    ("velocity_ball_to_goal", "stats_vel_ball_to_goal")):
            expected = float(np.ravel(theirs[player][their_key])[0])
            assert channels[ours_key] == pytest.approx(expected, rel=1e-6, abs=1e-9), ours_key


@pytest.mark.parametrize("version", ["2019", "2020"])
def test_walker_masses_gains_and_force_ranges_match_dm_control(version):
    from dm_control.locomotion.walkers import cmu_humanoid

    ours = football_env.parallel_env(walker_version=version).game.scene
    m = ours.model
    params = (cmu_humanoid._POSITION_ACTUATORS_V2020 if version == "2020"
              else cmu_humanoid._POSITION_ACTUATORS)
    for actuator in params:
        index = m.actuator(f"home_0/{actuator.name}").id
        np.testing.assert_allclose(m.actuator_forcerange[index], actuator.forcerange)
        # scaled position actuator: gain = kp * (joint range) / 2 for ctrl in [-1, 1]
        low, high = m.jnt_range[m.actuator_trnid[index, 0]]
        assert m.actuator_gainprm[index, 0] == pytest.approx(actuator.kp * (high - low) / 2)
    assert ours.num_actuators == 56
    if version == "2019":  # dm_control soccer's own humanoid, built independently
        from dm_control import mjcf

        walker = soccer.Humanoid(visual=soccer.Humanoid.Visual.JERSEY,
                                 marker_rgba=soccer.RGBA_BLUE, walker_id=0, name="home_0")
        reference = mjcf.Physics.from_mjcf_model(walker.mjcf_model).model
        masses = [m.body_mass[m.body(f"home_0/{reference.body(i).name}").id]
                  for i in range(1, reference.nbody)]
        # atol: a massless leaf body (the face) gets mjMINVAL once it has a free joint
        np.testing.assert_allclose(masses, reference.body_mass[1:], atol=1e-4)


def test_ball_goal_and_pitch_sizes_match_dm_control():
    scene = football_env.parallel_env().game.scene
    assert scene.model.geom_size[scene.ball_geom, 0] == pytest.approx(0.117)
    assert scene.model.body_mass[scene.ball_body] == pytest.approx(0.45)
    assert constants.GOAL_SIZE == pytest.approx(soccer.MINI_FOOTBALL_GOAL_SIZE)
    # dm_control: min/max size for 4 players from MINI_FOOTBALL areas per humanoid.
    lo = soccer._area_to_size(soccer.MINI_FOOTBALL_MIN_AREA_PER_HUMANOID * 4)
    hi = soccer._area_to_size(soccer.MINI_FOOTBALL_MAX_AREA_PER_HUMANOID * 4)
    game = football_env.parallel_env().game
    rng = np.random.default_rng(0)
    sizes = np.array([game.sample_pitch(rng) for _ in range(200)])
    assert (sizes >= lo - 1e-9).all() and (sizes <= hi + 1e-9).all()
    area_per_player = 4 * sizes[:, 0] * sizes[:, 1] / 4
    assert area_per_player.min() < 130 and area_per_player.max() > 320


def test_resized_pitch_matches_dm_control_pitch_built_at_that_size():
    import mujoco
    from dm_control import mjcf

    scene = football_env.parallel_env().game.scene
    scene.set_pitch(*SIZE)
    mujoco.mj_forward(scene.model, scene.data)
    arena = soccer.Pitch(size=SIZE, goal_size=soccer.MINI_FOOTBALL_GOAL_SIZE, field_box=True)
    physics = mjcf.Physics.from_mjcf_model(arena.mjcf_model)
    physics.forward()
    boxes = physics.bind(arena._field_box)
    np.testing.assert_allclose(scene.data.geom_xpos[scene.box_geom], boxes.xpos)
    np.testing.assert_allclose(scene.model.geom_size[scene.box_geom], boxes.size)
    np.testing.assert_allclose(scene.data.xpos[scene.wall_body], physics.bind(arena._walls).xpos)
    posts = arena.away_goal.mjcf_model.find_all("geom")
    ids = [scene.model.geom(f"away_goal/{g.name}").id for g in posts]
    np.testing.assert_allclose(scene.data.geom_xpos[ids], physics.bind(posts).xpos)
