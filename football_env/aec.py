"""The PettingZoo AEC view of football: ``parallel_to_aec`` with each action checked as given.

``parallel_to_aec`` stores each agent's action until the last agent of the cycle has
acted; a bad action would only fail then, blaming the step of a later agent and leaving
the cycle stuck until ``reset()``. Here ``step(action)`` checks the action of the agent
acting (``validation.check_action``) before it is stored, so a rejected action changes
nothing and that agent may act again.
"""

from __future__ import annotations

from typing import Any

from pettingzoo.utils.wrappers import BaseWrapper

from football_env.validation import check_action


class CheckedActions(BaseWrapper):
    """Rejects a live agent's NaN / inf, mis-shaped, non-numeric or None action at once; a
    terminated or truncated agent's must be None (PettingZoo's rule)."""

    def step(self, action: Any) -> None:
        agent = self.agent_selection
        if self.terminations.get(agent, False) or self.truncations.get(agent, False):
            if action is not None:
                raise ValueError(f"{agent!r} is done: its action must be None, got {action!r}")
        else:
            action = check_action(agent, action, self.action_space(agent).shape[0])
        super().step(action)
