"""TorchRL's documented integrations on the real envs (issue 10, items 2 to 5).

* ``PettingZooWrapper(env=football_env.parallel_env(), return_state=True)`` builds its info
  spec from the reset infos, so reset must carry every step key with numeric values, and
  ``check_env_specs`` plus a 100-step rollout must run; state and observations share float32
  (a centralised critic concatenates them).
* ``GymEnv(drill_id)`` passes ``frameskip=1`` and retries without it only on Python's
  standard ``unexpected keyword argument 'frameskip'`` message; ``import football_env``
  alone must register the drill ids.
"""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("torchrl", reason="TorchRL not installed: pip install "
                    "'humanoid-football[torchrl]' to run its integration tests")
import torch  # noqa: E402
from torchrl.envs import GymEnv, PettingZooWrapper  # noqa: E402
from torchrl.envs.utils import check_env_specs  # noqa: E402

import football_env  # noqa: E402 - also registers the drills (issue 10 item 5)

DRILL_IDS = ["HumanoidFollow-v0", "HumanoidDribble-v0", "HumanoidShoot-v0",
             "HumanoidKickToTarget-v0"]


def flat_keys(info: dict, prefix: str = "") -> set[str]:
    keys = set()
    for key, value in info.items():
        keys |= flat_keys(value, f"{prefix}{key}/") if isinstance(value, dict) else {prefix + key}
    return keys


def test_pettingzoo_wrapper_check_env_specs_and_rollout():
    raw = football_env.parallel_env()
    _, reset_infos = raw.reset(seed=0)
    env = PettingZooWrapper(env=raw, return_state=True, use_mask=False, seed=0)
    assert env.group_map == {"home": ["home_0", "home_1"], "away": ["away_0", "away_1"]}
    check_env_specs(env, seed=0)
    torch.manual_seed(0)  # the rollout's random actions
    rollout = env.rollout(100, break_when_any_done=False)
    assert rollout.batch_size == torch.Size([100])
    for group in env.group_map:
        info = rollout["next", group, "info"]
        assert set(info.keys()) == flat_keys(reset_infos["home_0"])
        assert info["score"].shape == (100, 2, 2)
    observation = rollout["home", "observation"]
    dtypes = {value.dtype for value in observation.values(include_nested=True, leaves_only=True)}
    assert dtypes == {rollout["state"].dtype} == {torch.float32}
    assert env.observation_spec["state"].dtype == torch.float32
    env.close()


@pytest.mark.parametrize("env_id", DRILL_IDS)
def test_gym_env_on_every_drill(env_id):
    env = GymEnv(env_id)  # probes frameskip=1, then builds without it
    check_env_specs(env, seed=0)
    torch.manual_seed(0)
    rollout = env.rollout(10, break_when_any_done=False)  # resets a drill that ends
    assert rollout.batch_size == torch.Size([10])
    assert np.isfinite(rollout["next", "reward"].numpy()).all()
    env.close()
