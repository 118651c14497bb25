"""Gymnasium single-agent view ``HumanoidFootball-v0``: you control ``home_0``.

Every other player is driven by a policy: a callable from that player's
observation to an action. The default drives them with uniformly random
actions in [-1, 1] (the paper's weakest evaluator, "acts randomly"), drawn from
a generator seeded by ``reset(seed=...)`` so seeded rollouts repeat exactly.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

import gymnasium as gym
import numpy as np

from football_env.parallel_env import FootballParallelEnv
from football_env.scenarios import with_scenario
from football_env.validation import check_action, check_seed

Policy = Callable[[Any], np.ndarray]


class RandomPolicy:
    """Uniform random actions in [-1, 1] from a seeded generator."""

    def __init__(self, size: int, rng: np.random.Generator):
        self.size, self.rng = size, rng

    def __call__(self, observation) -> np.ndarray:
        return self.rng.uniform(-1.0, 1.0, self.size)


class FootballSingleAgentEnv(gym.Env):
    """One player's view of a football match.

    Args:
      agent: the controlled agent (default ``home_0``).
      other_policies: a callable used for every other player, or a mapping from
        agent name to callable; missing agents get ``RandomPolicy``.
      scenario: "football" (default) or "probe" (``football_env.scenarios``).
      **env_kwargs: passed to ``FootballParallelEnv`` (team_size, walker, time_limit, ...).

    Reward: the game reward (+1 your team scores, -1 it concedes); ``info`` is this
    agent's info of the parallel env (the table in ``football_env.parallel_env``), the
    same keys and types at reset and every step. ``reset(options=...)`` places the
    kick-off as ``FootballParallelEnv.reset``.
    """

    metadata = {"render_modes": ["human", "rgb_array"],
                "render_fps": FootballParallelEnv.metadata["render_fps"]}

    def __init__(self, agent: str = "home_0",
                 other_policies: Policy | Mapping[str, Policy] | None = None,
                 scenario: str = "football", **env_kwargs):
        self.football = FootballParallelEnv(**with_scenario(scenario, env_kwargs))
        if agent not in self.football.possible_agents:
            raise ValueError(f"unknown agent {agent!r}; agents are {self.football.possible_agents}")
        self.agent = agent
        self.others = [a for a in self.football.possible_agents if a != agent]
        self._policy_rng = np.random.default_rng()
        self._user_policies = other_policies
        self._policies = self._make_policies(other_policies)
        self.observation_space = self.football.observation_space(agent)
        self.action_space = self.football.action_space(agent)
        self.metadata = dict(self.metadata, render_fps=self.football.metadata["render_fps"])
        self.render_mode = self.football.render_mode
        self._others_obs: dict[str, Any] = {}

    def _make_policies(self, policies) -> dict[str, Policy]:
        size = self.football.action_space(self.agent).shape[0]
        if policies is None or isinstance(policies, Mapping):
            given = dict(policies or {})
            unknown = set(given) - set(self.others)
            if unknown:
                raise ValueError(f"other_policies names unknown agents {sorted(unknown)}")
            return {a: given.get(a, RandomPolicy(size, self._policy_rng)) for a in self.others}
        if not callable(policies):
            raise TypeError("other_policies must be a callable or a mapping of agent -> callable")
        return {a: policies for a in self.others}

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """As ``FootballParallelEnv.reset``; a rejected seed or placement raises before
        anything changes (the other players' generator included)."""
        seed = check_seed(seed)
        observations, infos = self.football.reset(seed=seed, options=options)
        super().reset(seed=seed)
        if seed is not None:
            seeded = np.random.default_rng(seed + 1)
            self._policy_rng.bit_generator.state = seeded.bit_generator.state
        self._others_obs = {a: observations[a] for a in self.others}
        return observations[self.agent], infos[self.agent]

    def step(self, action):
        if not self.football.agents:  # the same errors as the parallel env, before any policy
            self.football.step({})
        # validated before the other players' policies draw from their generator, so a
        # rejected action leaves the env exactly as it was
        action = check_action(self.agent, action, self.action_space.shape[0])
        actions = {a: self._policies[a](self._others_obs[a]) for a in self.others}
        actions[self.agent] = action
        observations, rewards, terminations, truncations, infos = self.football.step(actions)
        self._others_obs = {a: observations[a] for a in self.others}
        return (observations[self.agent], rewards[self.agent], terminations[self.agent],
                truncations[self.agent], infos[self.agent])

    @property
    def walker_version(self) -> str:
        return self.football.walker_version

    @property
    def control_timestep(self) -> float:
        return self.football.control_timestep

    def render(self):
        return self.football.render()

    def close(self) -> None:
        self.football.close()
