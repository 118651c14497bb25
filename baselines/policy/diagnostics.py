"""Where a bounded policy's means lie: inside the action box, or pinned beyond it.

An MPO policy for a bounded Box is a Gaussian in the unbounded space whose samples the env
clips to [-1, 1] (``NumpyPolicy.to_env``). A mean outside the box acts like the bound
whatever its value, so a policy whose mean stays outside in some dimension does the same
thing there in every state: ``docs/league.md`` ("their means saturate") found a trained
BoxHead agent's kick pinned near -2.8, outside the box on every step.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from baselines.policy.numpy_policy import NumpyPolicy


def mean_statistics(policy: NumpyPolicy, env: Any, player: str | None = None, steps: int = 300,
                    matches: int = 4, seed: int = 0) -> dict[str, list[float]]:
    """Per action dimension, over the first ``steps`` steps of each of ``matches`` matches of
    ``env`` (a ParallelEnv, reset with seeds ``seed, seed + 1, ...``) in which ``player``
    (default the first) acts with ``policy``'s mean and everyone else uniformly at random
    (action spaces seeded with the match's seed):

    * ``outside``: the share of steps whose mean lies outside [-1, 1];
    * ``std``: the standard deviation of the mean over those states (near 0: the policy
      does not look at what it sees);
    * ``mean``: the average mean.

    One match's states vary a lot (one seed's share can be ten times another's), hence
    several.
    """
    if steps < 2 or matches < 1:
        raise ValueError(f"steps >= 2 (a spread needs two states) and matches >= 1 needed, "
                         f"got steps={steps}, matches={matches}")
    player = player or env.possible_agents[0]
    means: list[np.ndarray] = []
    for match_seed in range(seed, seed + matches):
        obs, _ = env.reset(seed=match_seed)
        for k, agent in enumerate(env.possible_agents):
            env.action_space(agent).seed(match_seed * 1009 + k)
        state, start = policy.initial_state(1), len(means)
        while len(means) - start < steps and env.agents:
            dist, state = policy.distribution(obs[player], state)
            means.append(np.asarray(dist.mean, np.float64).reshape(-1))
            actions = {a: env.action_space(a).sample() for a in env.agents}
            actions[player] = policy.to_env(dist.mean)
            obs, *_ = env.step(actions)
    m = np.asarray(means)
    return {"outside": np.round((np.abs(m) > 1.0).mean(0), 3).tolist(),
            "std": np.round(m.std(0), 3).tolist(), "mean": np.round(m.mean(0), 3).tolist()}
