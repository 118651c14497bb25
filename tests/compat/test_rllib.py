"""RLlib multi-agent PPO on football through ``ParallelPettingZooEnv`` (issue 10).

RLlib's documented PettingZoo integration: ``register_env(name, lambda cfg:
ParallelPettingZooEnv(football_env.parallel_env(...)))``, one policy per team
(``policy_mapping_fn``), and, because RLlib's default models take flat Box observations,
its ``FlattenObservations(multi_agent=True)`` env-to-module connector for football's
``Dict`` observations, or the env's own ``flatten_observations=True``. One training
iteration with a tiny batch, all local (no remote env runners or learners), on short
matches so that episodes end inside the batch.
"""

from __future__ import annotations

import numpy as np
import pytest

try:  # ray without RLlib's own dependencies (the ray extra alone) fails inside ray.tune
    import ray
    from ray.rllib.algorithms.ppo import PPOConfig
    from ray.rllib.connectors.env_to_module import FlattenObservations
    from ray.rllib.env.wrappers.pettingzoo_env import ParallelPettingZooEnv
    from ray.tune.registry import register_env
except ImportError as error:
    pytest.skip(f"RLlib not usable here ({error}): pip install 'humanoid-football[rllib]' "
                "to run its integration test", allow_module_level=True)

import football_env  # noqa: E402

TIME_LIMIT = 1.5  # s: 50 control steps per match
BATCH = 200  # agent steps per training iteration (4 agents x 50 steps: one whole match)

pytestmark = pytest.mark.slow  # Ray start-up plus one PPO iteration: about a minute


def team_policy(agent_id: str, episode=None, **kwargs) -> str:
    return agent_id.split("_")[0]  # "home_1" -> "home"


@pytest.fixture(scope="module")
def local_ray():
    ray.init(num_cpus=1, include_dashboard=False, log_to_driver=False)
    yield
    ray.shutdown()


@pytest.mark.parametrize("flatten", ["connector", "env"])
def test_multi_agent_ppo_one_iteration(local_ray, flatten):
    name = f"humanoid_football_{flatten}"
    register_env(name, lambda config: ParallelPettingZooEnv(football_env.parallel_env(
        time_limit=TIME_LIMIT, flatten_observations=flatten == "env")))
    runners = {"env_to_module_connector": lambda env, spaces, device: FlattenObservations(
        multi_agent=True)} if flatten == "connector" else {}
    config = (
        PPOConfig()
        .environment(name)
        .env_runners(num_env_runners=0, **runners)
        .learners(num_learners=0)
        .multi_agent(policies={"home", "away"}, policy_mapping_fn=team_policy)
        .training(train_batch_size_per_learner=BATCH, minibatch_size=100, num_epochs=1)
        .debugging(seed=0)
    )
    algo = config.build_algo()
    try:
        result = algo.train()
    finally:
        algo.stop()
    learners = result["learners"]
    assert {"home", "away"} <= set(learners)
    for team in ("home", "away"):
        assert np.isfinite(learners[team]["total_loss"])
    assert result["env_runners"]["num_episodes"] >= 1
