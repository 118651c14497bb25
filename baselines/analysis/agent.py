"""The analysed agent: any ``baselines.policy.Policy``.

Paper Sections 5-6 analyse an agent through three things: the action distribution after an
observation history, its internal (LSTM) state and its per-channel values. These are the
policy protocol's ``distribution`` and its optional ``representation`` and ``channels`` /
``values`` (``baselines.policy``, "The policy protocol"; ``docs/knowledge.md``). :func:`step`
reads all three into one :class:`PolicyStep`; :func:`initial_state` gives the kick-off state
or a random one. Two implementations live here: :class:`HistoryPolicy` (a third-party
function of the observation history) and :class:`MPOPolicy` (a ``baselines.mpo`` policy with
its multi-channel critic; torch). ``baselines.analysis.loading`` turns command-line specs
(Stage 3 runs, checkpoints, policy files) into policies.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from baselines.policy import ActionDistribution, Policy

Observation = dict[str, np.ndarray]
State = tuple[Any, ...]


@dataclass(frozen=True)
class PolicyStep:
    """What the analyses read of one step of a policy on a batch of ``B`` observations.

    Attributes:
      mean, std: (B, A) diagonal Gaussian action distribution (the policy's own action space).
      state: the next state (``()`` for a feed-forward policy).
      core: (B, D) internal state to probe (``representation``), or None when there is none.
      values: (B, K) per-channel values in ``value_channels(policy)`` order, or None.
    """

    mean: np.ndarray
    std: np.ndarray
    state: Any
    core: np.ndarray | None = None
    values: np.ndarray | None = None


def value_channels(policy: Policy) -> tuple[str, ...]:
    """The policy's value channels: its ``channels`` when it has ``values``, else ``()``."""
    if not callable(getattr(policy, "values", None)):
        return ()
    return tuple(getattr(policy, "channels", ()))


def initial_state(policy: Policy, batch_size: int, rng: np.random.Generator | None = None,
                  scale: float = 1.0) -> State:
    """The kick-off state for ``batch_size`` players; with ``rng`` every state array drawn
    uniformly in ``+-scale`` instead (the CPD footnote's random recurrent state)."""
    try:
        zero = tuple(policy.initial_state(batch_size))
    except TypeError:  # an initial_state() without a batch size: one state, repeated
        zero = tuple(np.repeat(np.asarray(z)[None], batch_size, 0)
                     for z in policy.initial_state())
    if rng is None:
        return zero
    return tuple(rng.uniform(-scale, scale, z.shape).astype(np.float32)
                 if isinstance(z, np.ndarray) else z for z in zero)


def representation_label(policy: Policy) -> str:
    """How the reports name what the knowledge probes read: ``"recurrent state"``,
    ``"torso output"`` (a feed-forward policy's ``representation``) or ``"none"``."""
    if len(initial_state(policy, 1)):
        return "recurrent state"
    return "torso output" if callable(getattr(policy, "representation", None)) else "none"


def step(policy: Policy, observations: Observation, state: State) -> PolicyStep:
    """One step of ``policy`` on batched ``observations``: the distribution, the internal
    state (``representation``; else a recurrent state of arrays, concatenated) and the
    per-channel values (``values``), each where the policy has it."""
    dist, nxt = policy.distribution(observations, state)
    mean, std = np.asarray(dist.mean, np.float64), np.asarray(dist.std, np.float64)
    b = len(mean)
    core = None
    if callable(getattr(policy, "representation", None)):
        core = np.asarray(policy.representation(observations, state), np.float64).reshape(b, -1)
    elif nxt and all(isinstance(x, np.ndarray) for x in nxt):
        core = np.concatenate([np.asarray(x, np.float64).reshape(b, -1) for x in nxt], 1)
    values = None
    channels = value_channels(policy)
    if channels:
        table = policy.values(observations, state)
        values = np.stack([np.asarray(table[c], np.float64).reshape(b) for c in channels], 1)
    return PolicyStep(mean, std, tuple(nxt), core, values)


def acts_through_decoder(policy: Policy) -> bool:
    """Whether ``policy`` acts in an NPMP latent space (its file's ``action_space``)."""
    meta = getattr(policy, "metadata", None) or {}
    return meta.get("action_space") == "npmp_latent"


def env_actions(policy: Policy, action: np.ndarray, observations: Observation) -> np.ndarray:
    """(B, A) actions of ``policy``'s own space -> what the football env takes: clipped to
    [-1, 1] joint controls, or latents decoded through the policy's decoder (batched
    ``observations`` give the proprioception)."""
    if acts_through_decoder(policy):
        return np.asarray(policy.decode(np.asarray(action, np.float32), observations),
                          np.float32)
    return np.clip(action, -1.0, 1.0).astype(np.float32)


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


class HistoryPolicy:
    """A third-party policy given as a function of the observation history (a ``Policy``).

    ``fn(history)`` receives the list of batched observations since the kick-off (oldest
    first, at most ``history`` of them) and returns ``(mean, std)`` or ``(mean, std, values)``
    with ``values`` (B, K) in ``channels`` order; with ``channels`` the policy has
    ``values``. It has no ``representation`` (its state is the observation history), so the
    knowledge probes refuse it.
    """

    def __init__(self, fn: Callable[[list[Observation]], tuple], history: int = 1,
                 channels: Sequence[str] = ()) -> None:
        if history < 1:
            raise ValueError(f"history must be at least one observation, got {history}")
        self.fn, self.history, self.channels = fn, int(history), tuple(channels)

    def initial_state(self, batch_size: int = 1) -> tuple:
        return ()

    def _call(self, observation: Observation, state: tuple) -> tuple[tuple, tuple]:
        hist = (*state, observation)[-self.history:]
        return self.fn(list(hist)), hist

    def distribution(self, observation: Observation, state: tuple
                     ) -> tuple[ActionDistribution, tuple]:
        out, hist = self._call(observation, state)
        return ActionDistribution(np.asarray(out[0], np.float64),
                                  np.asarray(out[1], np.float64)), hist

    def values(self, observation: Observation, state: tuple) -> dict[str, np.ndarray]:
        out, _ = self._call(observation, state)
        if len(out) < 3 or out[2] is None:
            raise ValueError(f"channels {self.channels} given, but fn returned no values")
        values = np.asarray(out[2], np.float64)
        return {c: values[:, k] for k, c in enumerate(self.channels)}


class MPOPolicy:
    """A ``baselines.mpo`` policy network, and its multi-channel critic when given, as a
    ``Policy`` with ``representation`` and (with a critic) ``channels`` / ``values``.

    The state is the policy LSTM's ``(h, c)`` followed by the critic LSTM's, as NumPy arrays
    (``()`` for feed-forward networks). ``representation`` is the policy LSTM's ``(h, c)``
    after the step; for a feed-forward network the torso output, the policy head's input
    (where the LSTM sits in a recurrent agent). ``values`` are the critic's per-channel
    ``Q_l(h_t, a)`` averaged over ``value_samples`` actions ``a ~ pi(.|h_t)`` (appendix
    "Probe Tasks": ``Q_scoring(s_0, a_0)`` with ``a_0 ~ pi``), drawn from a generator seeded
    with ``seed`` so repeated calls agree. ``channel_weights`` are the channels' ``alpha_l``.
    """

    def __init__(self, policy: Any, critic: Any | None = None, channels: Sequence[str] = (),
                 channel_weights: Sequence[float] | None = None, value_samples: int = 8,
                 seed: int = 0) -> None:
        import torch

        self.torch = torch
        self.policy = policy.eval()
        self.critic = critic.eval() if critic is not None else None
        self.channels = tuple(channels) if critic is not None else ()
        self.channel_weights = np.asarray(channel_weights if channel_weights is not None
                                          else np.ones(len(self.channels)), np.float64)
        self.value_samples = int(value_samples)
        self.seed = int(seed)
        self._split = len(policy.initial_state(1))

    @classmethod
    def from_config(cls, observation_space: Any, action_space: Any, config: Any,
                    state: dict[str, Any] | None = None, **kwargs: Any) -> MPOPolicy:
        """Networks built from an ``MPOConfig`` (freshly initialised unless ``state`` holds a
        learner's ``policy`` / ``critic`` state dicts)."""
        from baselines.mpo.actor import is_bounded
        from baselines.mpo.networks import CriticNetwork, PolicyNetwork

        action_dim, bounded = int(np.prod(action_space.shape)), is_bounded(action_space)
        policy = PolicyNetwork(observation_space, action_dim, config, bounded=bounded)
        critic = CriticNetwork(observation_space, action_dim, config, bounded=bounded)
        if state is not None:
            policy.load_state_dict(state["policy"])
            if "critic" in state:
                critic.load_state_dict(state["critic"])
        return cls(policy, critic, [c.name for c in config.channels],
                   [c.alpha for c in config.channels], **kwargs)

    @classmethod
    def from_policy_file(cls, source: Any, **kwargs: Any) -> MPOPolicy:
        """The torch networks of a loaded policy file (``baselines.policy.load_policy``) that
        carries its critic, built from the file's own architecture (its ``mpo_config`` and
        observation layout), never from a training configuration; ``decode`` and
        ``metadata`` are the file's."""
        import gymnasium as gym
        import torch

        from baselines.mpo.config import MPOConfig
        from baselines.mpo.networks import CriticNetwork, PolicyNetwork

        meta = source.metadata
        config = MPOConfig.from_dict(meta["mpo_config"])
        space = gym.spaces.Dict({k: gym.spaces.Box(-np.inf, np.inf, tuple(s), np.float32)
                                 for k, s in meta["architecture"]["observation_shapes"].items()}
                                ) if source.is_dict else gym.spaces.Box(
            -np.inf, np.inf, tuple(meta["architecture"]["observation_shapes"]["observation"]),
            np.float32)
        bounded = meta["action_space"] == "joints"
        size = int(meta["action_size"])
        policy = PolicyNetwork(space, size, config, bounded=bounded)
        policy.load_state_dict({k: torch.from_numpy(np.array(v)) for k, v in
                                source.net.t.items()})
        policy._std_scale = float(meta["architecture"]["std_scale"])
        critic = None
        if source.has_critic:
            critic = CriticNetwork(space, size, config, bounded=bounded)
            critic.load_state_dict({k: torch.from_numpy(np.array(v)) for k, v in
                                    source.critic_tensors.items()})
        info = meta.get("critic") or {}
        out = cls(policy, critic, info.get("channels", ()), info.get("channel_weights"),
                  **kwargs)
        out.source = source
        out.metadata = meta
        return out

    def decode(self, action: np.ndarray, observation: Any) -> np.ndarray:
        """Latent actions -> joint controls through the policy file's decoder."""
        source = getattr(self, "source", None)
        if source is None:
            raise ValueError("this MPOPolicy was not loaded from a policy file: no decoder")
        return source.decode(action, observation)

    def initial_state(self, batch_size: int = 1) -> State:
        nets = [self.policy] + ([self.critic] if self.critic is not None else [])
        return tuple(z.numpy() for net in nets for z in net.initial_state(batch_size))

    # ------------------------------------------------------------------ internals
    def _inputs(self, observation: Any, state: State) -> tuple[Any, tuple, tuple, bool]:
        """Time-major ``[1, B, ...]`` tensors, the policy and critic states, batched?"""
        from baselines.mpo.networks import map_obs, obs_to_torch

        enc = self.policy.torso.encoder
        if enc.is_dict:
            key = next(iter(enc.shapes))
            batched = np.ndim(observation[key]) > len(enc.shapes[key])
        else:
            batched = np.ndim(observation) > len(enc.box_shape)
        obs = map_obs(obs_to_torch(observation),
                      lambda x: x[None] if batched else x[None, None])
        tensors = tuple(self.torch.as_tensor(np.asarray(s), dtype=self.torch.float32)
                        for s in state)
        return obs, tensors[:self._split], tensors[self._split:], batched

    # ------------------------------------------------------------------ the protocol
    def distribution(self, observation: Any, state: State) -> tuple[ActionDistribution, State]:
        obs, p_state, c_state, batched = self._inputs(observation, state)
        with self.torch.no_grad():
            mean, std, p_state = self.policy(obs, p_state)
            if self.critic is not None and c_state:
                _, c_state = self.critic.embed(obs, c_state)
        mean, std = mean[0].numpy(), std[0].numpy()
        nxt = tuple(s.numpy() for s in (*p_state, *c_state))
        if not batched:
            mean, std = mean[0], std[0]
        return ActionDistribution(mean, std), nxt

    def representation(self, observation: Any, state: State) -> np.ndarray:
        obs, p_state, _, _ = self._inputs(observation, state)
        with self.torch.no_grad():
            z, p_state = self.policy.torso(obs, p_state)
        out = self.torch.cat(p_state, dim=-1) if p_state else z[0]
        return out.numpy()

    def values(self, observation: Any, state: State) -> dict[str, np.ndarray]:
        if self.critic is None:
            raise ValueError("this MPOPolicy has no critic, so no values")
        torch = self.torch
        obs, p_state, c_state, _ = self._inputs(observation, state)
        with torch.no_grad():
            mean, std, _ = self.policy(obs, p_state)
            emb, _ = self.critic.embed(obs, c_state)
            gen = torch.Generator().manual_seed(self.seed)
            eps = torch.randn((self.value_samples, *mean[0].shape), generator=gen)
            q = self.critic.q(emb[0], mean[0] + std[0] * eps).mean(0)  # [B, K]
        q = q.numpy().astype(np.float64)
        return {c: q[:, k] for k, c in enumerate(self.channels)}
