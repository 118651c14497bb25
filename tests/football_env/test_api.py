"""PettingZoo and Gymnasium API conformance."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from pettingzoo.test import api_test, parallel_api_test

import football_env
from football_env.rewards import channels_in

# Expected checker warnings, filtered with the reason:
# * PettingZoo's api_test warns "Observation is not a NumPy array" for every Dict
#   observation (its checks are written for Box observations); ours are Dicts by design
#   (``flatten_observations=True`` gives a Box).
# * Gymnasium's check_env warns about infinite Box bounds: positions, velocities and
#   accelerations have no finite bound (the bounded keys have theirs, see
#   ``ObservationBuilder.bounds``).
#   PettingZoo's api_test also says a Dict "probably should be" a Box or Discrete.
# * Both API tests reset with the made-up ``options={"options": 1}``, which the env
#   ignores with a warning (placement keys are ``ball_pos``, ``player_pos``,
#   ``player_yaw``).
DICT_OBSERVATION = "ignore:Observation is not a NumPy array"
NOT_BOX = "ignore:Observation space for each agent probably should be"
MADE_UP_OPTIONS = "ignore:reset options \\['options'\\] ignored"
UNBOUNDED = "ignore:.*A Box observation space (minimum|maximum) value is"


@pytest.mark.filterwarnings(DICT_OBSERVATION, MADE_UP_OPTIONS)
def test_parallel_api():
    parallel_api_test(football_env.parallel_env(time_limit=0.6), num_cycles=30)


@pytest.mark.filterwarnings(DICT_OBSERVATION, NOT_BOX, MADE_UP_OPTIONS)
def test_aec_api():
    api_test(football_env.env(time_limit=0.6), num_cycles=15)


@pytest.mark.filterwarnings(UNBOUNDED)
def test_gymnasium_single_agent_view_passes_check_env():
    env = gym.make("HumanoidFootball-v0", time_limit=0.6)
    check_env(env.unwrapped, skip_render_check=True)
    obs, info = env.reset(seed=3)
    assert env.observation_space.contains(obs)
    assert env.action_space.shape == (56,)


def test_agents_spaces_and_metadata():
    env = football_env.parallel_env()
    assert env.possible_agents == ["home_0", "home_1", "away_0", "away_1"]
    assert env.metadata["render_fps"] == 33 and env.metadata["is_parallelizable"]
    assert env.observation_space("home_0") is env.observation_space("home_0")
    space = env.observation_space("away_1")
    assert space["teammates"].shape == (1, 27) and space["opponents"].shape == (2, 27)
    assert env.action_space("home_0") == gym.spaces.Box(-1, 1, (56,), np.float32)
    obs, infos = env.reset(seed=0)
    assert all(space.contains(o) for o in obs.values())
    assert env.state().shape == env.state_space.shape
    with pytest.raises(ValueError, match="unknown agent"):
        env.observation_space("home_7")


@pytest.mark.parametrize("team_size", [1, 3])  # 11 v 11: tests/football_env/test_memory.py
def test_other_team_sizes(team_size):
    env = football_env.parallel_env(team_size=team_size, time_limit=0.3)
    obs, _ = env.reset(seed=0)
    assert len(env.agents) == 2 * team_size
    assert obs["home_0"]["opponents"].shape == (team_size, 27)
    if team_size > 1:
        assert obs["home_0"]["teammates"].shape == (team_size - 1, 27)
    else:  # no rows, no key: zero-size spaces break reshapes downstream
        assert "teammates" not in obs["home_0"]
        assert "teammates" not in env.observation_space("home_0").spaces
    env.step({a: env.action_space(a).sample() for a in env.agents})


@pytest.mark.parametrize("walker", ["boxhead", "humanoid"])
def test_one_v_one_spaces_have_no_zero_size_key_and_reshape_as_sb3_does(walker):
    """SB3's ``obs_to_tensor`` (its time-limit bootstrap on ``terminal_observation``)
    reshapes every key to ``(-1, *shape)``, which a zero-size key cannot do."""
    env = football_env.parallel_env(team_size=1, walker=walker, time_limit=0.3)
    obs, _ = env.reset(seed=0)
    space = env.observation_space("home_0")
    for key, box in space.spaces.items():
        assert int(np.prod(box.shape)) > 0, key
        assert obs["home_0"][key].reshape((-1, *box.shape)).shape == (1, *box.shape), key
    assert space.contains(obs["home_0"])
    flat = football_env.parallel_env(team_size=1, walker=walker, flatten_observations=True)
    flat_obs, _ = flat.reset(seed=0)
    np.testing.assert_array_equal(  # the flat layout is the Dict keys in order, unchanged
        flat_obs["home_0"], np.concatenate([obs["home_0"][k].ravel() for k in space.spaces]))


def test_team_size_validated():
    with pytest.raises(ValueError, match="team_size"):
        football_env.parallel_env(team_size=12)


@pytest.mark.filterwarnings(DICT_OBSERVATION, MADE_UP_OPTIONS)
def test_boxhead_walker_plays_the_same_game():
    env = football_env.parallel_env(walker="boxhead", time_limit=0.6)
    parallel_api_test(env, num_cycles=10)
    assert env.action_space("home_0").shape[0] == env.game.scene.num_actuators < 56


def test_bounded_keys_have_finite_documented_bounds():
    env = football_env.parallel_env(walker_version="2020")
    space = env.observation_space("home_0")
    for key in ("prev_action", "actuator_activation", "world_zaxis"):
        assert (space[key].low == -1).all() and (space[key].high == 1).all(), key
    assert (space["opponents"].low[:, 6:15] == -1).all()
    assert np.isinf(space["opponents"].low[:, :6]).all()
    assert np.isinf(space["joints_vel"].low).all()
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    for _ in range(20):
        obs, *_ = env.step({a: rng.uniform(-3, 3, 56) for a in env.agents})
        assert all(space.contains(o) for o in obs.values())


def test_flat_observations():
    env = football_env.parallel_env(flatten_observations=True)
    obs, _ = env.reset(seed=0)
    dict_env = football_env.parallel_env()
    dict_obs, _ = dict_env.reset(seed=0)
    flat = np.concatenate([np.ravel(dict_obs["home_1"][k]) for k in env.observation_keys])
    np.testing.assert_array_equal(obs["home_1"], flat)
    assert env.observation_space("home_1").shape == flat.shape


def test_reward_channels_and_events_in_infos():
    env = football_env.parallel_env()
    env.reset(seed=0)
    _, rewards, _, _, infos = env.step({a: np.zeros(56) for a in env.agents})
    channels = channels_in(infos["home_0"])
    assert set(channels) == {"scoring", "conceding", "closest_velocity_to_ball",
                             "velocity_ball_to_goal", "velocity_player_to_ball", "territory",
                             "vel_ball_to_teammate_after_kick", "match_result"}
    assert rewards["home_0"] == channels["scoring"] + channels["conceding"]
    # territory of the two teams sums to one
    total = channels_in(infos["home_0"])["territory"] + channels_in(infos["away_0"])[
        "territory"]
    assert total == pytest.approx(1.0)


def test_pitch_resampled_in_place_each_episode():
    env = football_env.parallel_env()
    model = env.game.scene.model
    sizes = set()
    for seed in range(4):
        env.reset(seed=seed)
        sizes.add(round(env.pitch()["length"], 6))
        assert env.game.scene.model is model  # never recompiled
    assert len(sizes) == 4


def test_subprocess_vector_env_steps_the_gymnasium_view():
    envs = gym.vector.AsyncVectorEnv(
        [lambda: gym.make("football_env:HumanoidFootball-v0", time_limit=0.3) for _ in range(2)],
        context="spawn",
    )
    try:
        obs, _ = envs.reset(seed=[0, 1])
        assert obs["joints_pos"].shape == (2, 56)
        assert not np.array_equal(obs["ball_ego_position"][0], obs["ball_ego_position"][1])
        for _ in range(3):
            obs, rewards, terms, truncs, infos = envs.step(envs.action_space.sample())
        assert rewards.shape == (2,)
    finally:
        envs.close()


def test_stable_baselines3_trains_on_the_gymnasium_view():
    pytest.importorskip("stable_baselines3")
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    env = gym.make("HumanoidFootball-v0", time_limit=0.6, flatten_observations=True)
    sb3_check_env(env.unwrapped)
    model = PPO("MlpPolicy", env, n_steps=32, batch_size=32, n_epochs=1, seed=0)
    model.learn(64)
    action, _ = model.predict(env.reset(seed=0)[0], deterministic=True)
    assert env.action_space.contains(action)
