"""The NumPy forward pass of exported MPO policies (no torch); format in ``baselines.policy``.

The computation mirrors ``baselines.mpo.networks`` layer by layer: LayerNormMLP encoders
(Linear -> LayerNorm -> tanh, then Linear -> ELU), the order-invariant pairwise player
attention, a single-layer LSTM (PyTorch gate order i, f, g, o) and the Gaussian head
``std = softplus(x) * std_scale + min_stddev``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol, runtime_checkable

import numpy as np

POLICY_FORMAT = "humanoid-football-policy"
#: Written version; version 1 files (no decoder, state or critic fields) are read too.
POLICY_VERSION = 2
READ_VERSIONS = (1, 2)
#: Prefix of the critic's tensors in a policy file that carries one (``critic_tensors``).
CRITIC_PREFIX = "critic."
_LOG_2PI = float(np.log(2.0 * np.pi))
_LN_EPS = 1e-5  # torch.nn.LayerNorm's default.

State = tuple[np.ndarray, ...]
Observation = np.ndarray | Mapping[str, np.ndarray]


@dataclass(frozen=True)
class ActionDistribution:
    """Diagonal Gaussian over the policy's action space, arrays ``[..., A]``."""

    mean: np.ndarray
    std: np.ndarray

    def sample(self, rng: np.random.Generator) -> np.ndarray:
        return (self.mean + self.std * rng.standard_normal(self.mean.shape)).astype(np.float32)

    def log_prob(self, action: np.ndarray) -> np.ndarray:
        z = (np.asarray(action) - self.mean) / self.std
        return (-0.5 * z**2 - np.log(self.std) - 0.5 * _LOG_2PI).sum(-1)


@runtime_checkable
class Policy(Protocol):
    """The policy protocol (module docstring of ``baselines.policy``): the required members.

    Optional members, used where present (``isinstance`` checks only the required ones):
    ``channels`` (value channel names) with ``values(observation, state) -> {channel:
    value}``, ``channel_weights`` (``alpha_l`` per channel) and ``representation(observation,
    state) -> (B, D)`` (the internal state the knowledge analyses probe).
    """

    def initial_state(self, batch_size: int = 1) -> State: ...

    def distribution(self, observation: Observation,
                     state: State) -> tuple[ActionDistribution, State]: ...


def policy_paths(path: str | Path) -> tuple[Path, Path]:
    """(``NAME.safetensors``, ``NAME.json``) for either file of a policy or its stem."""
    path = Path(path)
    if path.suffix in (".safetensors", ".json"):
        path = path.with_suffix("")
    return path.with_name(path.name + ".safetensors"), path.with_name(path.name + ".json")


# ----------------------------------------------------------------------------- layers
def _elu(x: np.ndarray) -> np.ndarray:
    return np.where(x > 0, x, np.expm1(np.minimum(x, 0.0)))


def _sigmoid(x: np.ndarray) -> np.ndarray:
    return 0.5 * (1.0 + np.tanh(0.5 * x))


def _softplus(x: np.ndarray) -> np.ndarray:
    return np.logaddexp(0.0, x)


def _softmax(x: np.ndarray, axis: int) -> np.ndarray:
    e = np.exp(x - x.max(axis=axis, keepdims=True))
    return e / e.sum(axis=axis, keepdims=True)


def mlp_tensor_names(prefix: str, num_layers: int) -> list[str]:
    """Module names of ``baselines.mpo.networks.mlp``: Linear 0, LayerNorm 1, tanh 2, then
    Linear / ELU pairs."""
    names = [f"{prefix}.0", f"{prefix}.1"]
    names += [f"{prefix}.{3 + 2 * (i - 1)}" for i in range(1, num_layers)]
    return names


class _Net:
    """Looks tensors up by module name and applies layers."""

    def __init__(self, tensors: Mapping[str, np.ndarray]) -> None:
        self.t = tensors

    def linear(self, name: str, x: np.ndarray) -> np.ndarray:
        return x @ self.t[f"{name}.weight"].T + self.t[f"{name}.bias"]

    def mlp(self, prefix: str, num_layers: int, x: np.ndarray) -> np.ndarray:
        names = mlp_tensor_names(prefix, num_layers)
        h = self.linear(names[0], x)
        mu = h.mean(-1, keepdims=True)
        var = ((h - mu) ** 2).mean(-1, keepdims=True)
        h = (h - mu) / np.sqrt(var + _LN_EPS) * self.t[f"{names[1]}.weight"] \
            + self.t[f"{names[1]}.bias"]
        h = np.tanh(h)
        for name in names[2:]:
            h = _elu(self.linear(name, h))
        return h


# ----------------------------------------------------------------------------- the policy
class NumpyPolicy:
    """An exported MPO Gaussian policy acting in NumPy (implements :class:`Policy`).

    ``policy(observation)`` takes one observation (an array, or a dict with at least
    ``observation_keys``) and returns the environment action; ``reset()`` clears the
    recurrent state. ``distribution`` is the stateless protocol method and also accepts a
    leading batch axis ``[B, ...]`` (with a state of batch ``B``); ``representation`` is the
    protocol's optional internal state. The teammate and opponent keys of a football policy
    take any number of players (the attention over player pairs is order- and
    count-invariant), so a policy trained 1v1 acts on 2v2 observations.
    """

    def __init__(self, tensors: Mapping[str, np.ndarray], metadata: Mapping[str, Any],
                 seed: int | None = 0, name: str = "policy", path: str | Path | None = None,
                 decoder: str | Path | None = None) -> None:
        self.metadata = dict(metadata)
        self.name = name
        self.path = None if path is None else Path(path)
        self._decoder_arg = decoder
        self._decoder: Any = None
        #: The critic's tensors (names without ``critic.``) when the file carries one.
        self.critic_tensors: dict[str, np.ndarray] = {}
        arch = self.metadata["architecture"]
        self.arch = arch
        self.net = _Net({k: np.asarray(v, np.float32) for k, v in tensors.items()})
        self.observation_keys = tuple(self.metadata["observation_keys"])
        self.action_size = int(self.metadata["action_size"])
        self.action_space_kind = str(self.metadata["action_space"])
        low, high = self.metadata.get("action_low"), self.metadata.get("action_high")
        self.action_low = None if low is None else np.asarray(low, np.float32)
        self.action_high = None if high is None else np.asarray(high, np.float32)
        self.shapes = {k: tuple(v) for k, v in arch["observation_shapes"].items()}
        self.is_dict = arch["observation"] == "dict"
        self.rng = np.random.default_rng(seed)
        self._state = self.initial_state()

    # ------------------------------------------------------------------ protocol
    def initial_state(self, batch_size: int = 1) -> State:
        if not self.arch["use_lstm"]:
            return ()
        z = np.zeros((batch_size, int(self.arch["lstm_size"])), np.float32)
        return (z, z.copy())

    def distribution(self, observation: Observation,
                     state: State) -> tuple[ActionDistribution, State]:
        """``pi(. | h_t)`` and the next state; ``observation`` unbatched or ``[B, ...]``."""
        x, state, batched = self._torso(observation, state)
        h = self.net.mlp("head", len(self.arch["policy_head_sizes"]), x)
        mean = self.net.linear("mean", h)
        std = _softplus(self.net.linear("std", h)) * float(self.arch["std_scale"]) \
            + float(self.arch["min_stddev"])
        if not batched:
            mean, std = mean[0], std[0]
        return ActionDistribution(mean.astype(np.float32), std.astype(np.float32)), state

    def representation(self, observation: Observation, state: State) -> np.ndarray:
        """``(B, D)`` internal state after ``observation``: the LSTM's concatenated ``(h, c)``,
        or for a feed-forward policy the torso output (the policy head's input)."""
        x, nxt, _ = self._torso(observation, state)
        out = np.concatenate(nxt, axis=-1) if nxt else x
        return out if out.ndim == 2 else out[None]

    def to_env(self, action: np.ndarray) -> np.ndarray:
        """Policy-space action -> env action: clip to [-1, 1] and rescale for bounded boxes."""
        action = np.asarray(action, np.float32)
        if self.action_low is None:
            return action
        a = np.clip(action, -1.0, 1.0)
        return self.action_low + 0.5 * (a + 1.0) * (self.action_high - self.action_low)

    # ------------------------------------------------------------------ the decoder
    @property
    def decoder_reference(self) -> dict[str, Any] | None:
        """The NPMP decoder this latent-space policy acts through (``baselines.policy.decoders``),
        None for a policy acting on the env's own actions."""
        return self.metadata.get("decoder")

    @property
    def decoder(self) -> Any:
        """The ``wrappers.NPMPDecoder`` of :attr:`decoder_reference` (loaded and hash-checked on
        first use); None without one."""
        if self._decoder is None and self.decoder_reference is not None:
            from baselines.policy.decoders import find_decoder

            self._decoder = find_decoder(self.decoder_reference, self.path or self.name,
                                         self._decoder_arg)
        return self._decoder

    def decode(self, action: np.ndarray, observation: Observation) -> np.ndarray:
        """Latent ``action`` (``[A]`` or ``[B, A]``) -> joint controls through :attr:`decoder`,
        from ``observation``'s proprioception (one dict, or batched ``[B, ...]``)."""
        decoder = self.decoder
        if decoder is None:
            raise ValueError(f"{self.name}: its file names no NPMP decoder to decode its "
                             f"{self.action_space_kind!r} actions through")
        z = np.asarray(action, np.float32)
        if z.ndim == 1:
            return decoder(decoder.flatten(observation)[None], z[None])[0]
        proprio = np.concatenate([np.asarray(observation[k], np.float32).reshape(len(z), -1)
                                  for k in decoder.proprio_keys], axis=-1)
        return decoder(proprio, z)

    @property
    def has_critic(self) -> bool:
        return bool(self.critic_tensors)

    # ------------------------------------------------------------------ convenience
    def reset(self) -> None:
        """Forgets the observation history (call at every episode start)."""
        self._state = self.initial_state()

    def __call__(self, observation: Observation, sample: bool = False) -> np.ndarray:
        """The env action for one observation: the mean, or a seeded sample with ``sample``."""
        dist, self._state = self.distribution(observation, self._state)
        action = dist.sample(self.rng) if sample else dist.mean
        return self.to_env(action)

    # ------------------------------------------------------------------ internals
    def _torso(self, observation: Observation, state: State) -> tuple[np.ndarray, State, bool]:
        obs, batched = self._batch(observation)
        x = self._encode(obs)
        state = tuple(np.asarray(s, np.float32) for s in state)
        if self.arch["use_lstm"]:
            if not state or state[0].shape[0] != x.shape[0]:
                raise ValueError(f"{self.name}: recurrent state for batch {x.shape[0]} needed "
                                 "(initial_state(batch_size))")
            x, state = self._lstm(x, state)
        return x, state, batched

    def _batch(self, observation: Observation) -> tuple[Observation, bool]:
        if self.is_dict:
            if not isinstance(observation, Mapping):
                raise TypeError(f"{self.name}: expects a dict observation with keys "
                                f"{list(self.observation_keys)}")
            spec = self.arch["observation_spec"]
            players = {spec["teammates"], spec["opponents"]} - {None}
            # a player key with no rows may be absent (football has no ``teammates`` in 1 v 1)
            missing = [k for k in self.observation_keys if k not in observation
                       and not (k in players and self.shapes[k][0] == 0)]
            if missing:
                raise KeyError(f"{self.name}: observation lacks keys {missing}")
            first = self.observation_keys[0]
            batched = np.ndim(observation[first]) > len(self.shapes[first])
            out = {}
            for k in self.observation_keys:
                if k not in observation:
                    continue
                v = np.asarray(observation[k], np.float32)
                out[k] = v if batched else v[None]
                # The player attention is order- and count-invariant: any number of players.
                got, want = out[k].shape[1:], self.shapes[k]
                fits = (len(got) == 2 and got[1:] == want[1:]) if k in players else got == want
                if not fits:
                    expected = f"(n, {want[-1]})" if k in players else str(want)
                    raise ValueError(f"{self.name}: observation {k!r} has shape "
                                     f"{np.shape(observation[k])}, expected {expected}")
            return out, batched
        shape = self.shapes["observation"]
        v = np.asarray(observation, np.float32)
        batched = v.ndim > len(shape)
        v = v if batched else v[None]
        if v.shape[1:] != shape:
            raise ValueError(f"{self.name}: observation has shape {np.shape(observation)}, "
                             f"expected {shape}")
        return v, batched

    def _cat(self, obs: Mapping[str, np.ndarray], keys: Sequence[str]) -> np.ndarray:
        return np.concatenate([obs[k].reshape(obs[k].shape[0], -1) for k in keys], axis=-1)

    def _encode(self, obs: Observation) -> np.ndarray:
        arch, net = self.arch, self.net
        layers = len(arch["encoder_sizes"])
        if not self.is_dict:
            return net.mlp("torso.encoder.proprio", layers, obs.reshape(obs.shape[0], -1))
        spec = arch["observation_spec"]
        parts = []
        if spec["proprio"]:
            parts.append(net.mlp("torso.encoder.proprio", layers, self._cat(obs, spec["proprio"])))
        if spec["context"]:
            parts.append(net.mlp("torso.encoder.context", layers, self._cat(obs, spec["context"])))
        base = np.concatenate(parts, axis=-1)
        if spec["teammates"] is None and spec["opponents"] is None:
            return base
        return np.concatenate([base, self._attention(base, obs, spec)], axis=-1)

    def _attention(self, query: np.ndarray, obs: Mapping[str, np.ndarray],
                   spec: Mapping[str, Any]) -> np.ndarray:
        net, arch = self.net, self.arch
        pre = "torso.encoder.attention"
        n_player = len(arch["player_encoder_sizes"])
        players = []
        for role, module in (("teammates", "teammate_encoder"), ("opponents", "opponent_encoder")):
            if spec[role] is not None and spec[role] in obs:  # absent: no rows
                players.append(net.mlp(f"{pre}.{module}", n_player, obs[spec[role]]))
        p = np.concatenate(players, axis=-2)  # [B, n, E]
        i, j = np.triu_indices(p.shape[-2])  # Pairs with replacement, torch.triu_indices order.
        pi, pj = p[..., i, :], p[..., j, :]
        pairs = np.concatenate([pi + pj, pi * pj], axis=-1)  # [B, P, 2E]
        q = net.mlp(f"{pre}.query_encoder", 1, query)[:, None, :]
        q = np.broadcast_to(q, (*pairs.shape[:-1], q.shape[-1]))
        v = net.mlp(f"{pre}.value_encoder", 2, np.concatenate([q, pairs], axis=-1))
        attn = _softmax(net.linear(f"{pre}.logits", v), axis=-2)  # [B, P, heads]
        heads, dim = int(arch["attention_heads"]), int(arch["attention_dim"])
        vals = net.linear(f"{pre}.values", v).reshape(*v.shape[:-1], heads, dim)
        out = (attn[..., None] * vals).sum(-3)  # [B, heads, D]
        return out.reshape(out.shape[0], heads * dim)

    def _lstm(self, x: np.ndarray, state: State) -> tuple[np.ndarray, State]:
        t = self.net.t
        h, c = state
        gates = (x @ t["torso.lstm.weight_ih_l0"].T + t["torso.lstm.bias_ih_l0"]
                 + h @ t["torso.lstm.weight_hh_l0"].T + t["torso.lstm.bias_hh_l0"])
        i, f, g, o = np.split(gates, 4, axis=-1)
        c = _sigmoid(f) * c + _sigmoid(i) * np.tanh(g)
        h = _sigmoid(o) * np.tanh(c)
        return h, (h, c)


# ----------------------------------------------------------------------------- loading
def _read_metadata(json_path: Path, header: Mapping[str, str] | None, where: str) -> dict:
    from baselines.common.files import parse_json, read_json
    from baselines.policy.validation import MAX_METADATA_BYTES

    if json_path.exists():
        meta = read_json(json_path, MAX_METADATA_BYTES, "policy metadata")
    elif header and POLICY_FORMAT in header:
        meta = parse_json(header[POLICY_FORMAT], where, "policy metadata")
    else:
        raise FileNotFoundError(f"{where}: metadata {json_path.name} not found (and none in "
                                "the safetensors header)")
    found = meta.get("format") if isinstance(meta, dict) else None
    if found != POLICY_FORMAT:
        raise ValueError(f"{where}: format {found!r}, expected {POLICY_FORMAT!r}")
    if meta.get("version") not in READ_VERSIONS:
        raise ValueError(f"{where}: policy format version {meta.get('version')!r}, this code "
                         f"reads versions {list(READ_VERSIONS)}")
    for key in ("architecture", "observation_keys", "action_size", "action_space", "tensors"):
        if key not in meta:
            raise ValueError(f"{where}: metadata lacks {key!r}")
    from baselines.policy.validation import check_sizes

    check_sizes(meta, where)  # before anything is allocated from these sizes
    if meta["architecture"].get("type") != "mpo_gaussian":
        raise ValueError(f"{where}: unknown architecture {meta['architecture'].get('type')!r}")
    if meta["action_space"] not in ("joints", "npmp_latent"):
        raise ValueError(f"{where}: action_space {meta['action_space']!r}, expected 'joints' "
                         "or 'npmp_latent'")
    if meta.get("decoder") is not None:
        from baselines.policy.decoders import check_reference

        check_reference(meta["decoder"], where, int(meta["action_size"]))
    return meta


def load_policy(path: str | Path, seed: int | None = 0,
                decoder: str | Path | None = None) -> NumpyPolicy:
    """Loads ``NAME.safetensors`` + ``NAME.json`` (``path`` is either file or the stem): the one
    loader of every agent file (Stage 2 experts and priors, Stage 3 agents and snapshots).

    Every size the JSON declares is checked against ``baselines.policy.validation`` bounds
    before anything is allocated. Raises ``FileNotFoundError`` for missing files and
    ``ValueError`` naming the file and the field or tensor for anything out of bounds or not
    matching the metadata (missing / unexpected tensors, wrong shapes or dtypes, non-finite
    values, a forward pass that fails). ``decoder``: the NPMP decoder file of a latent-space
    policy, when it is neither shipped nor where the policy file says (``policy.decoder``
    finds and hash-checks it on first use).
    """
    from baselines.common.extras import require

    safetensors = require("safetensors", "to load policy files")
    SafetensorError, safe_open = safetensors.SafetensorError, safetensors.safe_open
    weights, json_path = policy_paths(path)
    where = str(weights)
    if not weights.exists():
        raise FileNotFoundError(f"policy file {weights} not found")
    tensors: dict[str, np.ndarray] = {}
    try:
        with safe_open(str(weights), framework="numpy") as f:
            header = f.metadata()
            names = list(f.keys())
            meta = _read_metadata(json_path, header, where)
            expected = {k: tuple(v) for k, v in meta["tensors"].items()}
            expected.update({CRITIC_PREFIX + k: tuple(v)
                             for k, v in (meta.get("critic_tensors") or {}).items()})
            missing = sorted(set(expected) - set(names))
            extra = sorted(set(names) - set(expected))
            if missing or extra:
                raise ValueError(f"{where}: tensors missing {missing}, unexpected {extra} "
                                 "(compared with the metadata)")
            for name in names:
                value = f.get_tensor(name)
                if value.dtype.kind != "f":
                    raise ValueError(f"{where}: tensor {name!r} has dtype {value.dtype}, "
                                     "expected floating point")
                if tuple(value.shape) != expected[name]:
                    raise ValueError(f"{where}: tensor {name!r} has shape {tuple(value.shape)}, "
                                     f"metadata says {expected[name]}")
                if not np.isfinite(value).all():
                    raise ValueError(f"{where}: tensor {name!r} has non-finite values")
                tensors[name] = value
    except SafetensorError as error:
        raise ValueError(f"{where}: not a safetensors file ({error})") from error
    critic = {k[len(CRITIC_PREFIX):]: tensors.pop(k) for k in list(tensors)
              if k.startswith(CRITIC_PREFIX) and k[len(CRITIC_PREFIX):] in
              (meta.get("critic_tensors") or {})}
    policy = NumpyPolicy(tensors, meta, seed=seed, name=weights.stem, path=weights,
                         decoder=decoder)
    policy.critic_tensors = critic
    _dry_run(policy, where)
    return policy


def _dry_run(policy: NumpyPolicy, where: str) -> None:
    """One forward pass on zeros, so an inconsistent file fails at load, not mid-episode."""
    if policy.is_dict:
        obs: Observation = {k: np.zeros(policy.shapes[k], np.float32)
                            for k in policy.observation_keys}
    else:
        obs = np.zeros(policy.shapes["observation"], np.float32)
    try:
        dist, _ = policy.distribution(obs, policy.initial_state())
    except (KeyError, ValueError, IndexError) as error:
        raise ValueError(f"{where}: tensors do not fit the architecture ({error})") from error
    if dist.mean.shape != (policy.action_size,):
        raise ValueError(f"{where}: policy outputs {dist.mean.shape}, metadata says action_size "
                         f"{policy.action_size}")
