"""The threaded vector envs reproduce N single envs exactly (football_env.vector, drills.vector).

Each test compares against Gymnasium's own ``SyncVectorEnv`` of single envs (or N
single ``parallel_env``s), which defines the seeding (sub-env i gets s + i) and the
autoreset semantics; more matches than threads make some matches share a model.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import drills
import drills.vector
import football_env
from football_env.game import uniform_spawn
from football_env.rewards import CHANNEL_KEY_PREFIX
from football_env.vector import FootballSelfPlayVectorEnv, FootballVectorEnv


def goal_spawner(game, rng):
    """Uniform kick-off, but in about half the kick-offs the ball flies into the away goal."""
    uniform_spawn(game, rng)
    if rng.uniform() < 0.5:
        x = game.scene.pitch.half_length - 3.0
        game.scene.place_ball((x, 0.0, 0.5), (15.0, 0.0, 0.0))


#: BoxHead 2v2 on sampled pitches; 12 control steps per episode, goals in some sub-envs.
KWARGS = dict(walker="boxhead", time_limit=0.36, spawner=goal_spawner)


def assert_same(a, b, path="") -> None:
    """Equal trees of dicts / arrays / scalars, dtypes included (object arrays elementwise)."""
    if a is None or isinstance(a, (tuple, list)):
        assert type(a) is type(b) and (a is None or len(a) == len(b)), path
        for k, (x, y) in enumerate(zip(a or (), b or ())):
            assert_same(x, y, f"{path}[{k}]")
        return
    if isinstance(a, dict):
        assert isinstance(b, dict) and set(a) == set(b), (path, sorted(a), sorted(b))
        for k in a:
            assert_same(a[k], b[k], f"{path}/{k}")
        return
    a_arr, b_arr = np.asarray(a), np.asarray(b)
    if a_arr.dtype == object:
        assert b_arr.dtype == object and a_arr.shape == b_arr.shape, path
        for x, y in zip(a_arr.ravel(), b_arr.ravel()):
            assert_same(x, y, path)
        return
    assert a_arr.dtype == b_arr.dtype, (path, a_arr.dtype, b_arr.dtype)
    np.testing.assert_array_equal(a_arr, b_arr, err_msg=path)


def run_both(vector, reference, steps: int, seed: int = 5) -> dict[str, int]:
    """Steps both on the same random actions (everything compared, infos included);
    returns counts of goals and episode ends."""
    assert_same(vector.reset(seed=seed), reference.reset(seed=seed), "reset")
    rng = np.random.default_rng(seed)
    seen = {"goals": 0, "ends": 0}
    for t in range(steps):
        actions = rng.uniform(-1, 1, vector.action_space.shape).astype(np.float32)
        out, ref = vector.step(actions), reference.step(actions)
        assert_same(out, ref, f"step {t}")
        seen["goals"] += int(np.sum(ref[4].get("goal_team", -1) >= 0))
        seen["ends"] += int(np.sum(ref[2] | ref[3]))
    return seen


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
def test_football_vector_env_equals_sync_vector_env_of_single_envs(mode):
    vector = gym.make_vec("HumanoidFootball-v0", num_envs=3,
                          vectorization_mode="vector_entry_point", num_threads=2,
                          autoreset_mode=mode, **KWARGS)
    assert isinstance(vector, FootballVectorEnv)
    reference = gym.vector.SyncVectorEnv(
        [lambda: gym.make("HumanoidFootball-v0", **KWARGS) for _ in range(3)], autoreset_mode=mode)
    assert vector.single_observation_space == reference.single_observation_space
    assert vector.observation_space == reference.observation_space
    seen = run_both(vector, reference, steps=26)
    assert seen["goals"] and seen["ends"] >= 3  # the comparison covered goals and autoresets
    vector.close()


def test_autoreset_disabled_needs_masked_reset_and_matches_sync_flattened():
    mode = AutoresetMode.DISABLED
    kwargs = dict(KWARGS, time_limit=0.09, flatten_observations=True)  # 3 steps
    vector = FootballVectorEnv(2, num_threads=1, autoreset_mode=mode, **kwargs)
    reference = gym.vector.SyncVectorEnv(
        [lambda: gym.make("HumanoidFootball-v0", **kwargs) for _ in range(2)], autoreset_mode=mode)
    assert vector.single_observation_space == reference.single_observation_space
    assert vector.action_space == reference.action_space
    assert_same(vector.reset(seed=1), reference.reset(seed=1))
    actions = np.zeros(vector.action_space.shape, np.float32)
    for _ in range(3):
        assert_same(vector.step(actions), reference.step(actions))
    with pytest.raises(RuntimeError, match="reset_mask"):
        vector.step(actions)
    mask = np.array([True, False])
    assert_same(vector.reset(options={"reset_mask": mask}),
                reference.reset(options={"reset_mask": mask}))
    placed = {"ball_pos": (1.0, -2.0), "player_yaw": np.zeros(4)}  # contract 6, every env
    assert_same(vector.reset(seed=2, options=placed), reference.reset(seed=2, options=placed))
    with pytest.warns(UserWarning, match="ignored"):  # as the single env does
        vector.reset(options={"ball": (0, 0)})
    with pytest.raises(ValueError, match="ball_pos"):
        vector.reset(options={"ball_pos": (0, 0, 0, 0)})


def compare_self_play(kwargs: dict, n: int, threads: int, steps: int) -> None:
    """The self-play form against n ``parallel_env``s seeded 7 + i, NEXT_STEP autoreset."""
    vector = FootballSelfPlayVectorEnv(n, num_threads=threads, **kwargs)
    singles = [football_env.parallel_env(**kwargs) for _ in range(n)]
    agents = singles[0].possible_agents
    size = singles[0].action_space(agents[0]).shape[0]
    obs, infos = vector.reset(seed=7)
    assert obs["joints_pos"].shape[:2] == (n, len(agents))
    rng = np.random.default_rng(0)
    pending = [env.reset(seed=7 + i) for i, env in enumerate(singles)]
    for t in range(steps):
        for i in range(n):
            single_obs, single_infos = pending[i][0], pending[i][-1]
            for k, v in obs.items():
                np.testing.assert_array_equal(
                    v[i], np.stack([single_obs[a][k] for a in agents]), err_msg=f"{t} {k}")
            for j, a in enumerate(agents):
                for key, value in single_infos[a].items():
                    batched = infos[key]
                    per_player = (key in ("touched_ball", "fallen", "match_result")
                                  or key.startswith(CHANNEL_KEY_PREFIX))
                    row = batched[i, j] if per_player else batched[i]
                    np.testing.assert_array_equal(row, value, err_msg=f"{t} {key}")
        actions = rng.uniform(-1, 1, (n, len(agents), size))
        obs, rewards, terminated, truncated, infos = vector.step(actions)
        for i, env in enumerate(singles):
            if not env.agents:  # NEXT_STEP: the vector env reset this match
                pending[i] = env.reset()
                np.testing.assert_array_equal(rewards[i], 0.0)
                continue
            step = env.step(dict(zip(agents, actions[i])))
            pending[i] = step
            np.testing.assert_array_equal(rewards[i], [step[1][a] for a in agents])
            assert terminated[i] == step[2][agents[0]] and truncated[i] == step[3][agents[0]]
    vector.close()


def test_self_play_form_reproduces_parallel_envs_seeded_s_plus_i():
    compare_self_play(KWARGS, n=3, threads=2, steps=30)


@pytest.mark.parametrize("version", ["2019", pytest.param("2020", marks=pytest.mark.slow)])
def test_self_play_humanoids_sharing_a_model_reproduce_parallel_envs(version):
    compare_self_play(dict(team_size=1, walker_version=version, time_limit=0.15), n=2,
                      threads=1, steps=7)


@pytest.mark.slow
def test_self_play_humanoid_2v2_reproduces_parallel_envs():
    compare_self_play(dict(walker_version="2019", time_limit=0.6), n=3, threads=2, steps=25)


@pytest.mark.parametrize("drill_id", [
    "HumanoidDribble-v0", "HumanoidShoot-v0",  # moving target + ball; goals and terminations
    *[pytest.param(d, marks=pytest.mark.slow) for d in ("HumanoidFollow-v0",
                                                       "HumanoidKickToTarget-v0")]])
def test_drill_vector_envs_equal_sync_vector_env(drill_id):
    kwargs = dict(time_limit=0.15)  # 5 steps: the 8 steps cross an autoreset
    vector = gym.make_vec(drill_id, num_envs=2, vectorization_mode="vector_entry_point",
                          num_threads=1, **kwargs)  # the two drills share one model
    assert isinstance(vector, drills.vector.DrillVectorEnv)
    reference = gym.vector.SyncVectorEnv([lambda: gym.make(drill_id, **kwargs) for _ in range(2)])
    assert run_both(vector, reference, steps=8, seed=3)["ends"] >= 2
    vector.close()


def test_bad_input_is_refused_clearly():
    vector = FootballVectorEnv(2, num_threads=1, walker="boxhead")
    with pytest.raises(RuntimeError, match="before reset"):
        vector.step(np.zeros(vector.action_space.shape))
    vector.reset(seed=0)
    with pytest.raises(ValueError, match=r"shape \(2, 3\)"):
        vector.step(np.zeros((3, 3)))
    with pytest.raises(ValueError, match="NaN"):
        vector.step(np.full(vector.action_space.shape, np.nan))
    with pytest.raises(ValueError, match="render"):
        FootballVectorEnv(1, walker="boxhead", render_mode="rgb_array")


def test_mujoco_steps_release_the_gil():
    """The design's premise: while one thread is inside mj_step1 / mj_step2 another
    thread runs Python. With a 10 s switch interval a thread holding the GIL would keep
    it for its whole loop; the main thread must run before the loop ends."""
    import sys
    import threading

    import mujoco

    from football_env.scene import Scene

    scene = Scene(1, 1, "boxhead", "2019")
    mujoco.mj_forward(scene.model, scene.data)
    started, done = threading.Event(), threading.Event()

    def loop() -> None:
        for k in range(3000):
            mujoco.mj_step2(scene.model, scene.data)
            mujoco.mj_step1(scene.model, scene.data)
            if k == 0:
                started.set()
        done.set()

    interval = sys.getswitchinterval()
    sys.setswitchinterval(10.0)
    try:
        worker = threading.Thread(target=loop)
        worker.start()
        started.wait()  # waking up needs the GIL back from the looping worker
        ran_during_loop = not done.is_set()
        worker.join()
    finally:
        sys.setswitchinterval(interval)
    assert ran_during_loop


def test_many_matches_get_the_single_env_bits_of_every_reward_channel():
    """Eight 1v1 matches in one vector env: NumPy picks other inner loops for larger batches
    (``np.einsum`` did, by up to 1e-15 in ``reward_velocity_ball_to_goal``); every channel
    must still equal the single envs' bit for bit."""
    kwargs = {"walker": "boxhead", "team_size": 1, "time_limit": 0.6, "spawner": rolling_ball}
    vector = gym.make_vec("HumanoidFootball-v0", num_envs=8,
                          vectorization_mode="vector_entry_point", num_threads=2, **kwargs)
    reference = gym.vector.SyncVectorEnv(
        [lambda: gym.make("HumanoidFootball-v0", **kwargs) for _ in range(8)])
    run_both(vector, reference, steps=25)
    vector.close()


def rolling_ball(game, rng):
    """Uniform kick-off with the ball already rolling (a moving ball from the first step)."""
    uniform_spawn(game, rng)
    x, y = rng.uniform(-3.0, 3.0, 2)
    game.scene.place_ball((x, y, 0.2), (*rng.uniform(-6.0, 6.0, 2), 0.0))
