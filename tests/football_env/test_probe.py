"""The probe task: kick-off regions (Section 5 "Probe Task") and the probe score
(appendix "Probe Tasks") on constructed events."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

import football_env
from football_env import scenarios
from football_env.scenarios import ProbeRegions, probe_outcome, probe_score

R = ProbeRegions()


@pytest.fixture(scope="module")
def probe_env():
    env = football_env.parallel_env(spawner=scenarios.probe_spawn, time_limit=5.0)
    yield env
    env.close()


def inside(value: float, bounds: tuple[float, float]) -> bool:
    return bounds[0] - 1e-9 <= value <= bounds[1] + 1e-9


def test_probe_kick_off_regions(probe_env):
    sides = []
    for seed in range(40):
        probe_env.reset(seed=seed)
        state = probe_env.match_state()
        pos, ball = state["player_pos"][:, :2], state["ball_pos"][:2]
        assert probe_env.game.pitch.half_length == pytest.approx(
            scenarios.PROBE_PITCH_HALF_SIZE[0])
        assert inside(pos[0, 0], R.passer[0]) and inside(pos[0, 1], R.passer[1])
        assert pos[0, 0] < -probe_env.game.pitch.field_half_length / 3  # deep in its half
        assert inside(np.linalg.norm(ball - pos[0]), R.ball_distance)
        assert inside(pos[1, 0], R.receiver_x) and inside(abs(pos[1, 1]), R.receiver_abs_y)
        for k, box in enumerate(R.defenders):
            assert inside(pos[2 + k, 0], box[0]) and inside(pos[2 + k, 1], box[1])
        assert not state["touch"].any()
        sides.append(np.sign(pos[1, 1]))
    assert 12 <= sides.count(1.0) <= 28  # either wing with probability 1/2


def test_probe_kwargs_episode_lasts_five_seconds():
    env = football_env.parallel_env(**scenarios.probe_env_kwargs())
    env.reset(seed=0)
    steps = 0
    while env.agents:
        env.step({a: np.zeros(56) for a in env.agents})
        steps += 1
    assert steps == round(5.0 / 0.03)
    assert env.pitch()["length"] == pytest.approx(2 * scenarios.PROBE_PITCH_HALF_SIZE[0] - 4 * 0.61)


def test_probe_env_pickles_with_its_spawner(probe_env):
    probe_env.reset(seed=4)
    clone = pickle.loads(pickle.dumps(probe_env))
    assert isinstance(clone.game.spawner, scenarios.ProbeSpawner)
    np.testing.assert_array_equal(clone.reset(seed=9)[0]["home_1"]["joints_pos"],
                                  probe_env.reset(seed=9)[0]["home_1"]["joints_pos"])


def test_probe_spawn_needs_two_a_side():
    env = football_env.parallel_env(team_size=1, spawner=scenarios.probe_spawn)
    with pytest.raises(ValueError, match="2v2"):
        env.reset(seed=0)


def events(n_steps: int = 6):
    touch = np.zeros((n_steps, 4), dtype=bool)
    ball_vel = np.zeros((n_steps, 3))
    return touch, ball_vel


@pytest.mark.parametrize(("vy", "receiver_y", "score", "reason"), [
    (1.5, 7.0, 1.0, "towards_receiver"),
    (-1.5, -7.0, 1.0, "towards_receiver"),
    (-1.5, 7.0, 0.0, "away_from_receiver"),
    (1.5, -7.0, 0.0, "away_from_receiver"),
    (0.0, 7.0, 0.5, "straight"),
])
def test_probe_score_forward_first_touch(vy, receiver_y, score, reason):
    touch, ball_vel = events()
    touch[3, 0] = True
    ball_vel[3] = (4.0, vy, 0.0)
    ball_vel[4] = (4.0, -vy, 0.0)  # later velocities do not matter
    outcome = probe_outcome(touch, ball_vel, receiver_y)
    assert (outcome.score, outcome.step, outcome.reason) == (score, 3, reason)
    assert probe_score(touch, ball_vel, receiver_y) == score


def test_probe_score_only_the_first_passer_touch_counts():
    touch, ball_vel = events()
    touch[2, 0] = touch[4, 0] = True
    ball_vel[2], ball_vel[4] = (3.0, -1.0, 0.0), (3.0, 1.0, 0.0)
    assert probe_score(touch, ball_vel, 7.0) == 0.0


def test_probe_score_backwards_first_touch_is_neutral():
    touch, ball_vel = events()
    touch[2, 0] = True
    ball_vel[2] = (-2.0, 1.0, 0.0)
    assert probe_outcome(touch, ball_vel, 7.0).reason == "backwards"
    assert probe_score(touch, ball_vel, 7.0) == 0.5
    # for an away passer (attacking -x) the same kick goes forwards
    assert probe_score(touch, ball_vel, 7.0, attack_sign=-1.0) == 1.0


@pytest.mark.parametrize("defender_step", [1, 3])
def test_probe_score_defender_first_is_neutral(defender_step):
    touch, ball_vel = events()
    touch[3, 0] = True
    touch[defender_step, 3] = True  # before or in the same step as the passer
    ball_vel[3] = (4.0, 1.0, 0.0)
    assert probe_outcome(touch, ball_vel, 7.0).reason == "defender_first"
    assert probe_score(touch, ball_vel, 7.0) == 0.5


def test_probe_score_ignores_receiver_and_later_defender_touches():
    touch, ball_vel = events()
    touch[1, 1] = True  # the receiver
    touch[3, 0] = True
    touch[4, 2] = True  # a defender, after the pass
    ball_vel[3] = (4.0, 1.0, 0.0)
    assert probe_score(touch, ball_vel, 7.0) == 1.0


def test_probe_score_without_a_passer_touch():
    touch, ball_vel = events()
    assert probe_outcome(touch, ball_vel, 7.0) == scenarios.ProbeOutcome(0.5, -1, "no_touch")


def test_probe_score_validates_shapes():
    touch, ball_vel = events()
    with pytest.raises(ValueError, match=r"\(T, 3\)"):
        probe_score(touch, ball_vel[:-1], 7.0)


def test_probe_score_of_match_states():
    states = []
    for t in range(4):
        touch = np.zeros(4, dtype=bool)
        touch[0] = t == 2
        states.append({"touch": touch, "ball_vel": np.array([3.0, -0.5 if t == 2 else 0.0, 0.0]),
                       "player_pos": np.array([[-9, 0, 1], [0, -7.0, 1], [2, -1, 1], [2, 1, 1.0]])})
    assert scenarios.probe_score_of_states(states) == 1.0  # receiver on the -y wing


def test_probe_scenario_keyword_sets_the_defaults_and_explicit_keywords_win():
    import football_env
    from football_env import scenarios

    env = football_env.parallel_env(scenario="probe")
    assert env.config["time_limit"] == scenarios.PROBE_TIME_LIMIT
    assert env.config["pitch_half_size"] == scenarios.PROBE_PITCH_HALF_SIZE
    longer = football_env.parallel_env(scenario="probe", time_limit=8.0)
    assert longer.config["time_limit"] == 8.0
    with pytest.raises(ValueError, match="scenario"):
        football_env.parallel_env(scenario="penalties")
