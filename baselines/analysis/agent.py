"""The minimal agent protocol the knowledge analyses use, and its MPO implementation.

Paper Sections 5-6 analyse recurrent agents through three things: the action distribution
after an observation history, the recurrent (LSTM) state, and the per-channel values. Any
agent that offers these can be analysed (``docs/knowledge.md``)::

    class AnalysisAgent(Protocol):
        channels: tuple[str, ...]          # value channels ("scoring", ...), may be empty
        def initial_state(self, batch_size, rng=None): ...   # rng given: a random state
        def step(self, observations, state) -> PolicyStep: ...

``observations`` is one football observation per batch row (a dict of arrays with a leading
batch axis). A third-party policy that is just a function of the observation history plugs
in with :class:`HistoryAgent`, one of ``baselines.policy``'s protocol (exported policies) with
:class:`ProtocolAgent`; ``baselines.mpo`` checkpoints load as :class:`MPOAgent`
(``load_agent``).
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import numpy as np

Observation = dict[str, np.ndarray]


@dataclass(frozen=True)
class PolicyStep:
    """One step of an agent for a batch of ``B`` observations.

    Attributes:
      mean, std: (B, A) diagonal Gaussian action distribution (the policy's own action space).
      state: the next recurrent state (opaque; ``()`` for a feed-forward agent).
      core: (B, D) internal state to probe (an LSTM's concatenated (h, c) after this step), or
        None when the agent has none.
      values: (B, K) per-channel values in ``agent.channels`` order, or None.
    """

    mean: np.ndarray
    std: np.ndarray
    state: Any
    core: np.ndarray | None = None
    values: np.ndarray | None = None


class AnalysisAgent(Protocol):
    channels: tuple[str, ...]

    def initial_state(self, batch_size: int, rng: np.random.Generator | None = None) -> Any:
        """The state at a kick-off; with ``rng`` a random state (paper Sec. 5, CPD footnote)."""

    def step(self, observations: Observation, state: Any) -> PolicyStep:
        """Action distribution (and core state, values) after one more observation."""


def gaussian_kl(mean_p: np.ndarray, std_p: np.ndarray, mean_q: np.ndarray,
                std_q: np.ndarray) -> np.ndarray:
    """KL(N(mean_p, std_p) || N(mean_q, std_q)) of diagonal Gaussians, summed over the last
    axis (NumPy twin of ``baselines.mpo.distributions.gaussian_kl``)."""
    ratio = (np.asarray(std_p) / np.asarray(std_q)) ** 2
    diff = ((np.asarray(mean_p) - np.asarray(mean_q)) / np.asarray(std_q)) ** 2
    return 0.5 * np.sum(ratio + diff - 1.0 - np.log(ratio), axis=-1)


def stack_observations(observations: Sequence[Observation]) -> Observation:
    """Per-agent observations -> one dict with a leading batch axis."""
    return {k: np.stack([np.asarray(o[k]) for o in observations]) for k in observations[0]}


def flatten_observation(observations: Observation, keys: Sequence[str] | None = None
                        ) -> np.ndarray:
    """(B, F) float32 concatenation of the batch's observation arrays (sorted keys default)."""
    keys = sorted(observations) if keys is None else keys
    first = np.asarray(observations[keys[0]])
    b = first.shape[0]
    return np.concatenate([np.asarray(observations[k], np.float32).reshape(b, -1)
                           for k in keys], axis=1)


class HistoryAgent:
    """A third-party policy given as a function of the observation history.

    ``fn(history)`` receives the list of batched observations since the kick-off (oldest
    first, at most ``history`` of them) and returns ``(mean, std)`` or ``(mean, std, values)``
    with ``values`` (B, K) in ``channels`` order. The core state it exposes to the probes is
    None (the analyses that need one say so).
    """

    def __init__(self, fn: Callable[[list[Observation]], tuple], history: int = 1,
                 channels: Sequence[str] = ()) -> None:
        if history < 1:
            raise ValueError(f"history must be at least one observation, got {history}")
        self.fn, self.history, self.channels = fn, int(history), tuple(channels)

    def initial_state(self, batch_size: int, rng: np.random.Generator | None = None) -> tuple:
        return ()

    def step(self, observations: Observation, state: tuple) -> PolicyStep:
        hist = [*state, observations][-self.history:]
        out = self.fn(list(hist))
        mean, std = np.asarray(out[0], np.float64), np.asarray(out[1], np.float64)
        values = np.asarray(out[2], np.float64) if len(out) > 2 and out[2] is not None else None
        return PolicyStep(mean, std, tuple(hist), None, values)


class ProtocolAgent:
    """A ``baselines.policy.Policy`` (contract 4's minimal protocol: ``initial_state()``,
    ``distribution(observation, state) -> (ActionDistribution, state)``, optionally
    ``values(observation, state) -> {channel: value}``) behind :class:`AnalysisAgent`.

    Exported policies (``baselines.policy.load_policy``) load as this. The core state is the
    policy's recurrent state after the step, concatenated (None for a feed-forward policy); a
    random initial state draws every state array uniformly in +-``random_state_scale``.
    """

    def __init__(self, policy: Any, channels: Sequence[str] = (),
                 random_state_scale: float = 1.0) -> None:
        self.policy = policy
        has_values = callable(getattr(policy, "values", None))
        self.channels = tuple(channels or getattr(policy, "channels", ())) if has_values else ()
        self.random_state_scale = float(random_state_scale)

    def initial_state(self, batch_size: int, rng: np.random.Generator | None = None) -> tuple:
        try:
            zero = tuple(self.policy.initial_state(batch_size))
        except TypeError:  # the protocol's initial_state() takes no batch size
            zero = tuple(np.repeat(np.asarray(z)[None], batch_size, 0)
                         for z in self.policy.initial_state())
        if rng is None:
            return zero
        s = self.random_state_scale
        return tuple(rng.uniform(-s, s, np.shape(z)).astype(np.float32) for z in zero)

    def step(self, observations: Observation, state: tuple) -> PolicyStep:
        dist, nxt = self.policy.distribution(observations, state)
        b = len(np.asarray(dist.mean))
        core = (np.concatenate([np.asarray(x, np.float64).reshape(b, -1) for x in nxt], 1)
                if nxt else None)
        values = None
        if self.channels:
            table = self.policy.values(observations, state)
            values = np.stack([np.asarray(table[c], np.float64).reshape(b)
                               for c in self.channels], 1)
        return PolicyStep(np.asarray(dist.mean, np.float64), np.asarray(dist.std, np.float64),
                          tuple(nxt), core, values)


class MPOAgent:
    """A ``baselines.mpo`` policy (and its multi-channel critic) behind :class:`AnalysisAgent`.

    The core state is the policy LSTM's (h, c) after the step (the encoder output for a
    feed-forward policy). Values are the critic's per-channel ``Q_l(h_t, a)`` averaged over
    ``value_samples`` actions ``a ~ pi(.|h_t)`` (appendix "Probe Tasks": ``Q_scoring(s_0, a_0)``
    with ``a_0 ~ pi``), drawn from a generator seeded with ``seed`` so repeated calls agree.
    ``random_state_scale``: a random initial state draws (h, c) uniformly in +-scale.
    """

    def __init__(self, policy: Any, critic: Any | None = None, channels: Sequence[str] = (),
                 channel_weights: Sequence[float] | None = None, value_samples: int = 8,
                 random_state_scale: float = 1.0, seed: int = 0) -> None:
        import torch

        self.torch = torch
        self.policy = policy.eval()
        self.critic = critic.eval() if critic is not None else None
        self.channels = tuple(channels) if critic is not None else ()
        self.channel_weights = np.asarray(channel_weights if channel_weights is not None
                                          else np.ones(len(self.channels)), np.float64)
        self.value_samples = int(value_samples)
        self.random_state_scale = float(random_state_scale)
        self.seed = int(seed)

    @classmethod
    def from_config(cls, observation_space: Any, action_space: Any, config: Any,
                    state: dict[str, Any] | None = None, **kwargs: Any) -> MPOAgent:
        """Networks built from an ``MPOConfig`` (freshly initialised unless ``state`` holds a
        learner's ``policy`` / ``critic`` state dicts)."""
        from baselines.mpo.networks import CriticNetwork, PolicyNetwork

        action_dim = int(np.prod(action_space.shape))
        policy = PolicyNetwork(observation_space, action_dim, config)
        critic = CriticNetwork(observation_space, action_dim, config)
        if state is not None:
            policy.load_state_dict(state["policy"])
            if "critic" in state:
                critic.load_state_dict(state["critic"])
        return cls(policy, critic, [c.name for c in config.channels],
                   [c.alpha for c in config.channels], **kwargs)

    def _random(self, batch_size: int, rng: np.random.Generator, net: Any) -> tuple:
        zero = net.initial_state(batch_size)
        s = self.random_state_scale
        return tuple(self.torch.as_tensor(rng.uniform(-s, s, tuple(z.shape)),
                                          dtype=self.torch.float32) for z in zero)

    def initial_state(self, batch_size: int, rng: np.random.Generator | None = None) -> tuple:
        nets = [self.policy] + ([self.critic] if self.critic is not None else [])
        if rng is None:
            return tuple(net.initial_state(batch_size) for net in nets)
        return tuple(self._random(batch_size, rng, net) for net in nets)

    def step(self, observations: Observation, state: tuple) -> PolicyStep:
        from baselines.mpo.networks import map_obs, obs_to_torch

        torch = self.torch
        obs = map_obs(obs_to_torch(observations), lambda x: x.unsqueeze(0))
        with torch.no_grad():
            mean, std, p_state = self.policy(obs, state[0])
            mean, std = mean[0], std[0]
            if p_state:
                core = torch.cat(p_state, dim=-1).numpy()
            else:
                core = self.policy.torso.encoder(map_obs(obs, lambda x: x[0])).numpy()
            values, new_state = None, (p_state,)
            if self.critic is not None:
                emb, c_state = self.critic.embed(obs, state[1])
                gen = torch.Generator().manual_seed(self.seed)
                eps = torch.randn((self.value_samples, *mean.shape), generator=gen)
                q = self.critic.q(emb[0], mean + std * eps)  # [S, B, K]
                values = q.mean(0).numpy().astype(np.float64)
                new_state = (p_state, c_state)
        return PolicyStep(mean.numpy().astype(np.float64), std.numpy().astype(np.float64),
                          new_state, core.astype(np.float64), values)


#: Globals a Trainer checkpoint may hold besides tensors (NumPy arrays of its replay).
_NUMPY_GLOBALS = ("numpy.ndarray", "numpy.dtype", "numpy._core.multiarray._reconstruct",
                  "numpy.core.multiarray._reconstruct")


def _load_checkpoint(path: Path) -> dict[str, Any]:
    """``torch.load(weights_only=True)``, allowing only NumPy's array globals."""
    import torch

    unsafe = torch.serialization.get_unsafe_globals_in_checkpoint(path)
    bad = [g for g in unsafe if g not in _NUMPY_GLOBALS and not g.startswith("numpy.dtypes.")]
    if bad:
        raise ValueError(f"{path}: checkpoint holds objects other than tensors and NumPy "
                         f"arrays ({bad}); expected a baselines.mpo Trainer checkpoint")
    allowed: list[Any] = [getattr(np.dtypes, n) for n in dir(np.dtypes) if n.endswith("DType")]
    for name in unsafe:
        module, _, attr = name.rpartition(".")
        allowed.append(getattr(importlib.import_module(module), attr))
    with torch.serialization.safe_globals(allowed):
        return torch.load(path, weights_only=True, map_location="cpu")


def fresh_mpo_config(observation_space: Any, seed: int = 0) -> Any:
    """The small LSTM football configuration used for freshly initialised agents."""
    from baselines.mpo.football import FOOTBALL_CHANNELS, football_observation_spec
    from baselines.mpo.presets import smoke_config

    return smoke_config(observation_spec=football_observation_spec(observation_space),
                        channels=FOOTBALL_CHANNELS, use_lstm=True, seed=seed)


def load_agent(spec: str, observation_space: Any, action_space: Any) -> AnalysisAgent:
    """An agent from a command-line ``spec``:

    * ``init`` or ``init:SEED``: a freshly initialised ``baselines.mpo`` LSTM agent
      (``fresh_mpo_config``), for smoke runs;
    * a ``baselines.mpo`` Trainer checkpoint (``checkpoint.pt`` or the folder holding it);
    * an exported policy (``NAME.json`` / ``NAME.safetensors``, contract 4), loaded with
      ``baselines.policy.load_policy`` as a :class:`ProtocolAgent` (no values: it carries no
      critic);
    * ``package.module:factory``: ``factory(observation_space, action_space)`` returns any
      :class:`AnalysisAgent` (third-party agents).
    """
    from baselines.common.extras import require

    if spec == "init" or spec.startswith("init:"):
        require("torch", "to build a baselines.mpo agent")
        import torch

        seed = int(spec.partition(":")[2] or 0)
        torch.manual_seed(seed)
        return MPOAgent.from_config(observation_space, action_space,
                                    fresh_mpo_config(observation_space, seed), seed=seed)
    path = Path(spec)
    if path.suffix in (".json", ".safetensors") and path.is_file():
        from baselines.policy import load_policy

        return ProtocolAgent(load_policy(path))
    if path.is_dir():
        path = path / "checkpoint.pt"
    if path.is_file():
        require("torch", "to load a baselines.mpo checkpoint")
        from baselines.mpo.config import MPOConfig

        ckpt = _load_checkpoint(path)
        if "config" not in ckpt or "learner" not in ckpt:
            raise ValueError(f"{path}: expected a baselines.mpo Trainer checkpoint with "
                             f"'config' and 'learner', got keys {sorted(ckpt)}")
        return MPOAgent.from_config(observation_space, action_space,
                                    MPOConfig.from_dict(ckpt["config"]), ckpt["learner"])
    module, sep, attr = spec.partition(":")
    if sep and module and attr:
        factory = getattr(importlib.import_module(module), attr)
        return factory(observation_space, action_space)
    raise ValueError(f"agent {spec!r}: expected 'init[:SEED]', a baselines.mpo checkpoint "
                     "(file or folder), an exported policy (.json / .safetensors) or "
                     "'package.module:factory'")
