"""Per-agent sequence adder and a uniform sequence replay (appendix MPO: "off-policy data
sampled from an agent-specific replay buffer").

An agent's trajectory is cut into overlapping windows of ``L = burn_in + T + 1`` steps, one
every ``period`` steps, never crossing an episode boundary. Each step holds
``(obs_t, a_t, log mu(a_t|h_t), r_t [M channels], d_t, valid_t)``; when an episode ends an extra
step with the final observation (``valid = 0``) is appended so truncated episodes bootstrap
from it, and windows that run past the end are zero-padded (``valid = 0``). The recurrent
state of the actor at the first step of a window is stored with it (R2D2's "stored state").
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

Obs = np.ndarray | dict[str, np.ndarray]
Batch = dict[str, np.ndarray]


def _obs_items(obs: Obs) -> dict[str, np.ndarray]:
    if isinstance(obs, dict):
        return {f"obs/{k}": np.asarray(v, dtype=np.float32) for k, v in obs.items()}
    return {"obs": np.asarray(obs, dtype=np.float32)}


class SequenceAdder:
    """Turns one agent's stream of steps into fixed-length sequences."""

    def __init__(self, length: int, period: int) -> None:
        if not 1 <= period < length:
            raise ValueError("need 1 <= period < length (consecutive windows share a step)")
        self.length, self.period = length, period
        self._steps: list[dict[str, np.ndarray]] = []
        self._states: list[Sequence[np.ndarray]] = []

    def reset(self) -> None:
        self._steps, self._states = [], []

    def add(
        self,
        obs: Obs,
        state: Sequence[np.ndarray],
        action: np.ndarray,
        log_prob: float,
        rewards: np.ndarray,
        discount: float,
    ) -> list[Batch]:
        """Records step t (``obs`` is o_t, ``state`` the actor state before acting at t)."""
        step = _obs_items(obs)
        step.update(
            action=np.asarray(action, np.float32),
            log_prob=np.float32(log_prob),
            reward=np.asarray(rewards, np.float32),
            discount=np.float32(discount),
            valid=np.float32(1.0),
        )
        return self._push(step, state)

    def end_episode(self, final_obs: Obs, state: Sequence[np.ndarray]) -> list[Batch]:
        """Appends the final observation (no transition) and flushes padded windows."""
        template = self._steps[-1] if self._steps else None
        step = _obs_items(final_obs)
        if template is not None:
            for k in ("action", "log_prob", "reward", "discount", "valid"):
                step[k] = np.zeros_like(template[k])
        out = self._push(step, state) if template is not None else []
        while len(self._steps) >= 2 and self._steps[0]["valid"] > 0:
            out.append(self._emit(pad=True))
            self._drop()
        self.reset()
        return out

    def _push(self, step: dict[str, np.ndarray], state: Sequence[np.ndarray]) -> list[Batch]:
        self._steps.append(step)
        self._states.append([np.asarray(s, np.float32) for s in state])
        if len(self._steps) < self.length:
            return []
        seq = self._emit(pad=False)
        self._drop()
        return [seq]

    def _drop(self) -> None:
        self._steps = self._steps[self.period:]
        self._states = self._states[self.period:]

    def _emit(self, pad: bool) -> Batch:
        steps = self._steps[: self.length]
        seq = {k: np.stack([s[k] for s in steps]) for k in steps[0]}
        if pad and len(steps) < self.length:
            n = self.length - len(steps)
            seq = {k: np.concatenate([v, np.zeros((n, *v.shape[1:]), v.dtype)]) for k, v in
                   seq.items()}
        for i, s in enumerate(self._states[0]):
            seq[f"state_{i}"] = s
        return seq


class SequenceReplay:
    """Fixed-capacity FIFO of sequences with uniform sampling."""

    def __init__(self, capacity: int) -> None:
        self.capacity = capacity
        self._data: dict[str, np.ndarray] = {}
        self._next = 0
        self._size = 0

    def __len__(self) -> int:
        return self._size

    def add(self, seq: Batch) -> None:
        if not self._data:
            self._data = {k: np.zeros((self.capacity, *v.shape), v.dtype) for k, v in seq.items()}
        for k, v in seq.items():
            self._data[k][self._next] = v
        self._next = (self._next + 1) % self.capacity
        self._size = min(self._size + 1, self.capacity)

    def sample(self, batch_size: int, rng: np.random.Generator) -> Batch:
        if self._size == 0:
            raise RuntimeError("cannot sample from an empty replay")
        idx = rng.integers(0, self._size, size=batch_size)
        return {k: v[idx] for k, v in self._data.items()}

    def state_dict(self) -> dict[str, Any]:
        return {
            "capacity": self.capacity,
            "next": self._next,
            "size": self._size,
            "data": {k: v[: self._size].copy() for k, v in self._data.items()},
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.capacity = state["capacity"]
        self._next, self._size = state["next"], state["size"]
        self._data = {}
        for k, v in state["data"].items():
            self._data[k] = np.zeros((self.capacity, *v.shape[1:]), v.dtype)
            self._data[k][: len(v)] = v
