"""Policy and critic networks (appendix "Agent Architecture").

Torso: 2-layer MLP encoders for proprioception and task context; for football additionally
teammate / opponent encoders, pairwise player encodings (pairs with replacement) and an
order-invariant multi-head attention queried by the proprioception+context encoding. The
concatenated state embedding feeds an LSTM core (optional: feed-forward for quick benchmarks),
then a Gaussian policy head or a critic head with one output per reward channel.

Every module works on arbitrary leading dimensions; cores are time-major ``[T, B, ...]``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import gymnasium as gym
import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

from baselines.mpo.config import MPOConfig, ObservationSpec

Observation = torch.Tensor | dict[str, torch.Tensor]
RecurrentState = tuple[torch.Tensor, ...]  # (h, c) of the LSTM, or () for feed-forward.


def mlp(in_dim: int, sizes: Sequence[int], activate_final: bool = True) -> nn.Sequential:
    """Acme-style LayerNormMLP: Linear -> LayerNorm -> tanh, then Linear -> ELU layers."""
    layers: list[nn.Module] = []
    for i, size in enumerate(sizes):
        layers.append(nn.Linear(in_dim, size))
        last = i == len(sizes) - 1
        if i == 0:
            layers += [nn.LayerNorm(size), nn.Tanh()]
        elif activate_final or not last:
            layers.append(nn.ELU())
        in_dim = size
    return nn.Sequential(*layers)


def _flat_dim(space: gym.Space) -> int:
    if not isinstance(space, gym.spaces.Box):
        raise TypeError(f"only Box leaves are supported, got {space}")
    return int(np.prod(space.shape)) if space.shape else 1


def _flatten(x: torch.Tensor, event_shape: tuple[int, ...]) -> torch.Tensor:
    lead = x.shape[: x.dim() - len(event_shape)]
    return x.reshape(*lead, -1)


class PlayerAttention(nn.Module):
    """Order-invariant attention over pairwise player encodings (appendix Agent Architecture).

    Players (teammates, then opponents) are encoded by their own 2-layer MLPs. For all
    C(n + 1, 2) unordered pairs with replacement (i <= j) a symmetric pair encoding
    ``[e_i + e_j, e_i * e_j]`` is concatenated with the encoded query and fed to the value
    encoder; each of ``num_heads`` heads computes an attention mask over the pairs and returns
    the weighted sum of its value projection. Permuting teammates or opponents permutes the
    pairs, which the softmax-weighted sum ignores.
    """

    def __init__(
        self,
        query_dim: int,
        teammate_dim: int | None,
        opponent_dim: int | None,
        player_sizes: Sequence[int],
        num_heads: int,
        head_dim: int,
    ) -> None:
        super().__init__()
        e = player_sizes[-1]
        self.teammate_encoder = mlp(teammate_dim, player_sizes) if teammate_dim else None
        self.opponent_encoder = mlp(opponent_dim, player_sizes) if opponent_dim else None
        self.query_encoder = mlp(query_dim, (head_dim * num_heads,))
        hidden = head_dim * num_heads
        self.value_encoder = mlp(hidden + 2 * e, (hidden, hidden))
        self.logits = nn.Linear(hidden, num_heads)
        self.values = nn.Linear(hidden, hidden)
        self.num_heads, self.head_dim = num_heads, head_dim
        self.out_dim = hidden

    def forward(
        self, query: torch.Tensor, teammates: torch.Tensor | None, opponents: torch.Tensor | None
    ) -> torch.Tensor:
        players = []
        if self.teammate_encoder is not None and teammates is not None:
            players.append(self.teammate_encoder(teammates))
        if self.opponent_encoder is not None and opponents is not None:
            players.append(self.opponent_encoder(opponents))
        p = torch.cat(players, dim=-2)  # [..., n, E]
        n = p.shape[-2]
        i, j = torch.triu_indices(n, n, device=p.device)  # Pairs with replacement.
        pi, pj = p[..., i, :], p[..., j, :]
        pairs = torch.cat([pi + pj, pi * pj], dim=-1)  # [..., P, 2E], symmetric in (i, j).
        q = self.query_encoder(query).unsqueeze(-2).expand(*pairs.shape[:-1], -1)
        v = self.value_encoder(torch.cat([q, pairs], dim=-1))  # [..., P, H*D]
        attn = torch.softmax(self.logits(v), dim=-2)  # [..., P, heads]
        vals = self.values(v).unflatten(-1, (self.num_heads, self.head_dim))  # [..., P, h, D]
        out = (attn.unsqueeze(-1) * vals).sum(-3)  # [..., heads, D]
        return out.flatten(-2)


class ObservationEncoder(nn.Module):
    """State embedding: concat(psi_proprio(x), psi_context(c)[, attention(players)]).

    Box observations are flattened into a single MLP encoder. Dict observations use
    ``ObservationSpec``; with an empty spec all keys (sorted) are treated as proprioception.
    """

    def __init__(self, space: gym.Space, config: MPOConfig) -> None:
        super().__init__()
        spec = config.observation_spec
        self.is_dict = isinstance(space, gym.spaces.Dict)
        if not self.is_dict:
            self.box_shape = tuple(space.shape)
            self.proprio = mlp(_flat_dim(space), config.encoder_sizes)
            self.out_dim = config.encoder_sizes[-1]
            return
        if not spec.proprio and not spec.context and not spec.uses_players:
            spec = ObservationSpec(proprio=tuple(sorted(space.spaces)))
        players = [k for k in (spec.teammates, spec.opponents) if k is not None]
        present = [k for k in players if k in space.spaces]
        missing = [k for k in (*spec.proprio, *spec.context) if k not in space.spaces]
        if missing or (players and not present):
            raise KeyError(f"observation keys {missing or players} not in {list(space.spaces)}")
        self.spec = spec
        self.shapes = {k: tuple(s.shape) for k, s in space.spaces.items()}
        for key in players:  # a player key the space lacks has no rows (teammates in 1 v 1)
            self.shapes.setdefault(key, (0, self.shapes[present[0]][-1]))
        sizes = config.encoder_sizes
        self.proprio = mlp(sum(_flat_dim(space[k]) for k in spec.proprio), sizes) \
            if spec.proprio else None
        self.context = mlp(sum(_flat_dim(space[k]) for k in spec.context), sizes) \
            if spec.context else None
        base = sizes[-1] * (int(self.proprio is not None) + int(self.context is not None))
        if base == 0:
            raise ValueError("the observation spec needs proprio or context keys")
        self.out_dim = base
        self.attention = None
        if spec.uses_players:
            self.attention = PlayerAttention(
                query_dim=base,
                teammate_dim=self.shapes[spec.teammates][-1] if spec.teammates else None,
                opponent_dim=self.shapes[spec.opponents][-1] if spec.opponents else None,
                player_sizes=config.player_encoder_sizes,
                num_heads=config.attention_heads,
                head_dim=config.attention_dim,
            )
            self.out_dim += self.attention.out_dim

    def _cat(self, obs: dict[str, torch.Tensor], keys: Sequence[str]) -> torch.Tensor:
        return torch.cat([_flatten(obs[k], self.shapes[k]) for k in keys], dim=-1)

    def forward(self, obs: Observation) -> torch.Tensor:
        if not self.is_dict:
            return self.proprio(_flatten(obs, self.box_shape))
        parts = []
        if self.proprio is not None:
            parts.append(self.proprio(self._cat(obs, self.spec.proprio)))
        if self.context is not None:
            parts.append(self.context(self._cat(obs, self.spec.context)))
        base = torch.cat(parts, dim=-1)
        if self.attention is None:
            return base
        tm = obs.get(self.spec.teammates) if self.spec.teammates else None  # absent: no rows
        op = obs.get(self.spec.opponents) if self.spec.opponents else None
        return torch.cat([base, self.attention(base, tm, op)], dim=-1)


class RecurrentTorso(nn.Module):
    """Encoder followed by an optional single-layer LSTM, unrolled time-major."""

    def __init__(self, space: gym.Space, config: MPOConfig) -> None:
        super().__init__()
        self.encoder = ObservationEncoder(space, config)
        self.lstm = nn.LSTM(self.encoder.out_dim, config.lstm_size) if config.use_lstm else None
        self.out_dim = config.lstm_size if config.use_lstm else self.encoder.out_dim

    def initial_state(self, batch_size: int) -> RecurrentState:
        if self.lstm is None:
            return ()
        z = torch.zeros(batch_size, self.lstm.hidden_size)
        return (z, z.clone())

    def forward(
        self, obs: Observation, state: RecurrentState
    ) -> tuple[torch.Tensor, RecurrentState]:
        """``obs`` is ``[T, B, ...]``; returns ``[T, B, out_dim]`` and the final state."""
        x = self.encoder(obs)
        if self.lstm is None:
            return x, ()
        h, c = state
        y, (h, c) = self.lstm(x, (h.unsqueeze(0), c.unsqueeze(0)))
        return y, (h.squeeze(0), c.squeeze(0))


class PolicyNetwork(nn.Module):
    """Diagonal Gaussian policy pi(a | h_t) over the unbounded (pre-clipping) action space.

    ``bounded`` says whether the env's Box is bounded (actions get clipped to [-1, 1] later) or
    unbounded (an NPMP latent); it only picks the default initial stddev
    (``MPOConfig.initial_stddev``).
    """

    def __init__(self, space: gym.Space, action_dim: int, config: MPOConfig,
                 bounded: bool = True) -> None:
        super().__init__()
        self.config, self.bounded = config, bounded  # Read by baselines.policy.export_policy.
        self.torso = RecurrentTorso(space, config)
        self.head = mlp(self.torso.out_dim, config.policy_head_sizes)
        self.mean = nn.Linear(config.policy_head_sizes[-1], action_dim)
        self.std = nn.Linear(config.policy_head_sizes[-1], action_dim)
        # Acme's MultivariateNormalDiagHead init: small mean weights, std = init_stddev at 0.
        nn.init.uniform_(self.mean.weight, -1e-4, 1e-4)
        nn.init.zeros_(self.mean.bias)
        self._std_scale = config.initial_stddev(bounded) / F.softplus(torch.zeros(())).item()
        self._min_std = config.min_stddev

    def initial_state(self, batch_size: int) -> RecurrentState:
        return self.torso.initial_state(batch_size)

    def forward(
        self, obs: Observation, state: RecurrentState
    ) -> tuple[torch.Tensor, torch.Tensor, RecurrentState]:
        """``[T, B, ...]`` observations -> mean, std ``[T, B, A]`` and the next state."""
        z, state = self.torso(obs, state)
        h = self.head(z)
        std = F.softplus(self.std(h)) * self._std_scale + self._min_std
        return self.mean(h), std, state


class CriticNetwork(nn.Module):
    """Q_l(h_t, a) for every reward channel l: shared torso over history, action at the head.

    The LSTM summarises the observation history only, so one unroll serves every sampled
    action. With ``bounded`` (a bounded Box) actions are clipped to [-1, 1] before the head, as
    the environment sees them; unbounded (latent) actions enter unchanged.
    """

    def __init__(self, space: gym.Space, action_dim: int, config: MPOConfig,
                 bounded: bool = True) -> None:
        super().__init__()
        self.bounded = bounded
        self.torso = RecurrentTorso(space, config)
        self.head = mlp(self.torso.out_dim + action_dim, config.critic_head_sizes)
        self.out = nn.Linear(config.critic_head_sizes[-1], config.num_channels)

    def initial_state(self, batch_size: int) -> RecurrentState:
        return self.torso.initial_state(batch_size)

    def embed(self, obs: Observation, state: RecurrentState) -> tuple[torch.Tensor, RecurrentState]:
        return self.torso(obs, state)

    def q(self, embedding: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        """``embedding [..., D]`` (broadcast over leading sample axes of ``action [..., A]``).

        The head's first layer is ``W [e; a] + b = (W_e e + b) + W_a a``: the embedding part
        is computed once per state and broadcast over the sampled actions, which is the same
        value as concatenating ``[e, a]`` per sample (up to float summation order) at a
        fraction of the cost when many actions share a state (the E-step's N samples).
        """
        if self.bounded:
            action = action.clamp(-1.0, 1.0)
        first = self.head[0]
        d = embedding.shape[-1]
        hidden = F.linear(action, first.weight[:, d:].contiguous())
        hidden = hidden.add_(F.linear(embedding, first.weight[:, :d], first.bias))
        return self.out(self.head[1:](hidden))


def obs_to_torch(obs: np.ndarray | dict[str, np.ndarray]) -> Observation:
    """Numpy (dict of) arrays -> float32 torch tensors."""
    if isinstance(obs, dict):
        return {k: torch.as_tensor(np.asarray(v), dtype=torch.float32) for k, v in obs.items()}
    return torch.as_tensor(np.asarray(obs), dtype=torch.float32)


def map_obs(obs: Observation, fn: Callable[[torch.Tensor], torch.Tensor]) -> Observation:
    """Applies ``fn`` to the tensor or to every value of a dict observation."""
    if isinstance(obs, dict):
        return {k: fn(v) for k, v in obs.items()}
    return fn(obs)


def count_parameters(module: nn.Module) -> int:
    return sum(p.numel() for p in module.parameters())


__all__ = [
    "CriticNetwork",
    "ObservationEncoder",
    "PlayerAttention",
    "PolicyNetwork",
    "RecurrentTorso",
    "count_parameters",
    "map_obs",
    "mlp",
    "obs_to_torch",
]
