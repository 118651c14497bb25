"""All MPO hyperparameters in one dataclass.

Defaults follow Acme's MPO (``acme/agents/jax/mpo/config.py`` and ``GaussianPolicyLossConfig``)
unless stated otherwise; paper references are to Liu et al., "From Motor Control to Team Play in
Simulated Humanoid Football" (Sec. 3.1 inner loop, Sec. 3.4 prior-KL objective, appendix
"Policy Optimization with MPO" and "Agent Architecture").
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

ENV_REWARD = "reward"
"""Channel name that refers to the scalar reward returned by ``env.step``."""

BOUNDED_INIT_STDDEV = 0.7
"""Initial policy stddev for actions in [-1, 1] (Acme's ``init_scale``)."""
UNBOUNDED_INIT_STDDEV = 1.0
"""Initial policy stddev for unbounded (latent) actions: the AR(1) prior's N(0, I) marginal."""


@dataclass(frozen=True)
class RewardChannel:
    """One shaping-reward channel l with its own discount gamma_l and coefficient alpha_l.

    The surrogate objective (Sec. 3.1, Eq. SurrogateObjectiveGeneral) is
    ``sum_l alpha_l * sum_t gamma_l^t r_l``; the critic has one output head per channel.
    ``name`` is read from the info's flat key ``info["reward_<name>"]``
    (``football_env.rewards.channel_key``), except ``"reward"`` (``ENV_REWARD``), which
    always refers to the environment's scalar reward (not to an info key ``reward_reward``).
    """

    name: str = ENV_REWARD
    alpha: float = 1.0
    gamma: float = 0.99


@dataclass(frozen=True)
class ObservationSpec:
    """Which observation keys play which role in the football torso (appendix Agent Architecture).

    For Box observations leave everything empty. For Dict observations, ``proprio`` and
    ``context`` keys are flattened and concatenated into the two MLP encoders; ``teammates`` and
    ``opponents`` name arrays of shape ``(n, F)`` processed by the order-invariant attention.
    Keys not listed anywhere are ignored.
    """

    proprio: tuple[str, ...] = ()
    context: tuple[str, ...] = ()
    teammates: str | None = None
    opponents: str | None = None

    @property
    def uses_players(self) -> bool:
        return self.teammates is not None or self.opponents is not None


@dataclass
class MPOConfig:
    """Hyperparameters of multi-channel MPO with Retrace (one dataclass, documented defaults)."""

    # --- Reward channels (Sec. 3.1; appendix MPO "Policy Evaluation").
    channels: tuple[RewardChannel, ...] = (RewardChannel(),)

    # --- Policy evaluation (Retrace, Munos et al. 2016).
    retrace_lambda: float = 0.95  # Acme retrace_lambda.

    # --- E-step (Abdolmaleki et al. 2018; Acme GaussianPolicyLossConfig).
    # Action samples per state from the target policy, used for the non-parametric q and for
    # the Retrace value estimate V(s) = E_pi Q(s, .).
    num_samples: int = 20
    epsilon: float = 0.1  # KL(q || pi_old) bound of the E-step.
    epsilon_mean: float = 2.5e-3  # Decoupled M-step trust region on the mean.
    epsilon_stddev: float = 1e-6  # Decoupled M-step trust region on the stddev.
    per_dim_constraining: bool = True  # One Lagrange multiplier per action dimension.
    # Acme-style handling of bounded actions: the policy lives in unbounded space, the env and the
    # critic see clip(a, -1, 1), and a second E-step objective -||a - clip(a)|| with its own
    # temperature (MO-MPO, bound ``epsilon_penalty``) keeps the policy inside the bounds.
    # Unbounded Box action spaces (``Box(-inf, inf)``, e.g. the NPMP latent of
    # ``wrappers.NPMPLatentAction``) are used as they are: no clipping anywhere and no penalty.
    # Acme's 1e-3 let trained BoxHead means drift outside the box and stay pinned there; the
    # Stage 3 ``boxhead`` preset uses 0.02 (docs/league.md, "their means saturate"). Check
    # other bounded tasks with ``baselines.policy.diagnostics.mean_statistics``.
    action_penalization: bool = True
    epsilon_penalty: float = 1e-3
    # Initial values of the duals (passed through softplus, as in Acme).
    init_temperature: float = 10.0
    init_alpha_mean: float = 10.0
    init_alpha_stddev: float = 1000.0

    # --- Prior-KL regulariser (Sec. 3.4, Eq. "objective"): lambda * KL(pi || sum_i beta_i mu_i).
    prior_kl_lambda: float = 0.0  # lambda; 0 disables the regulariser.
    prior_weights: tuple[float, ...] = ()  # beta_i (normalised); empty = uniform over priors.
    prior_kl_samples: int = 16  # Monte-Carlo samples for the mixture KL.

    # --- Networks (appendix Agent Architecture).
    observation_spec: ObservationSpec = field(default_factory=ObservationSpec)
    encoder_sizes: tuple[int, ...] = (256, 256)  # 2-layer MLP feature encoders.
    player_encoder_sizes: tuple[int, ...] = (64, 64)  # Teammate / opponent encoders.
    attention_heads: int = 6  # "we compute 6 attention masks".
    attention_dim: int = 64  # Per-head key / value size.
    use_lstm: bool = True  # LSTM cores in policy and critic ("process history").
    lstm_size: int = 256
    policy_head_sizes: tuple[int, ...] = (256,)
    critic_head_sizes: tuple[int, ...] = (256, 256)  # Action enters here; 1 layer is too weak.
    # Stddev of the Gaussian head at initialisation; None picks by the action space:
    # 0.7 for bounded boxes (Acme's init_scale, actions live in [-1, 1]) and 1.0 for unbounded
    # ones, the N(0, I) marginal of the NPMP's AR(1) latent prior (paper Sec. 3.2 and appendix
    # "NPMP"), so the untrained policy explores the latent region the decoder was trained on.
    init_stddev: float | None = None
    min_stddev: float = 1e-6

    # --- Replay of sequences (per agent).
    sequence_length: int = 10  # Unroll length T used for the losses (T+1 steps stored).
    burn_in: int = 0  # Extra leading steps that only warm up the LSTM state (R2D2).
    sequence_period: int = 5  # Stride between stored sequences of one agent.
    replay_capacity: int = 100_000  # In sequences.
    min_replay_size: int = 1_000  # In environment steps before learning starts.
    batch_size: int = 64  # Sequences per learner step.
    # The replay ratio: sampled transitions per environment step (Acme's samples_per_insert,
    # counted in transitions; Acme MPO's default 32.0, the value here). Updates are due every
    # batch_size * sequence_length / replay_ratio env steps (``train.updates_due``), so
    # replay_ratio = batch_size * sequence_length is one update per env step. The paper does not
    # state its ratio (its learners and actors run asynchronously on separate machines).
    replay_ratio: float = 32.0
    # Acme's samples_per_insert_tolerance_rate (0.1): with ``parallel`` the actor may run ahead
    # of the updates owed by ``replay_tolerance * min_replay_size * replay_ratio /
    # (batch_size * sequence_length)`` updates (at least one; Acme's error buffer
    # ``min_replay_size * tolerance * samples_per_insert``, in samples) before it waits for
    # the learner; the learner never samples more than is owed.
    replay_tolerance: float = 0.1

    # --- Optimisation (Acme defaults).
    policy_lr: float = 1e-4
    critic_lr: float = 1e-4
    dual_lr: float = 1e-2
    grad_norm_clip: float = 40.0
    target_update_period: int = 100  # Hard copy every N learner steps (Acme default) ...
    target_update_tau: float | None = None  # ... or Polyak averaging with this rate when set.

    # --- Training loop.
    num_envs: int = 1  # Independent agents acting (one replay adder each).
    # Acting and learning in parallel (``baselines.mpo.parallel``): the learner and the replay
    # in their own process, publishing policy weights every ``weights_period`` updates, the
    # rate limiter holding ``replay_ratio``. False: the synchronous loop (exact, seeded).
    parallel: bool = False
    weights_period: int = 10
    learner_threads: int | None = None  # Torch threads for learning (parallel.learner_threads).
    eval_every: int = 5_000
    eval_episodes: int = 5
    checkpoint_every: int = 10_000
    checkpoint_replay: bool = True  # Store replay in checkpoints for exact resumption.
    seed: int = 0

    def __post_init__(self) -> None:
        self.channels = tuple(self.channels)
        if not self.channels:
            raise ValueError("at least one reward channel is required")
        if len({c.name for c in self.channels}) != len(self.channels):
            raise ValueError("reward channel names must be unique")
        if self.sequence_length < 1 or self.burn_in < 0:
            raise ValueError("sequence_length >= 1 and burn_in >= 0 required")
        if self.burn_in and not self.use_lstm:
            raise ValueError("burn_in only makes sense with use_lstm=True")
        if self.init_stddev is not None and not self.init_stddev > 0:
            raise ValueError(f"init_stddev must be positive or None, got {self.init_stddev!r}")
        if not self.replay_ratio > 0:
            raise ValueError(f"replay_ratio must be positive, got {self.replay_ratio!r}")
        if self.replay_tolerance < 0 or self.weights_period < 1:
            raise ValueError("replay_tolerance >= 0 and weights_period >= 1 required")
        if any(w < 0 for w in self.prior_weights):
            raise ValueError("prior weights beta_i must be non-negative")

    def initial_stddev(self, bounded: bool) -> float:
        """``init_stddev``, or its default for a bounded (0.7) or unbounded (1.0) action space."""
        if self.init_stddev is not None:
            return float(self.init_stddev)
        return BOUNDED_INIT_STDDEV if bounded else UNBOUNDED_INIT_STDDEV

    @property
    def num_channels(self) -> int:
        return len(self.channels)

    @property
    def stored_length(self) -> int:
        """Steps stored per sequence: burn-in + T unrolled steps + 1 bootstrap step."""
        return self.burn_in + self.sequence_length + 1

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> MPOConfig:
        d = dict(d)
        d["channels"] = tuple(RewardChannel(**c) for c in d.get("channels", ()))
        if "observation_spec" in d:
            spec = dict(d["observation_spec"])
            spec["proprio"] = tuple(spec.get("proprio", ()))
            spec["context"] = tuple(spec.get("context", ()))
            d["observation_spec"] = ObservationSpec(**spec)
        for k in ("encoder_sizes", "player_encoder_sizes", "policy_head_sizes",
                  "critic_head_sizes", "prior_weights"):
            if k in d:
                d[k] = tuple(d[k])
        return cls(**d)
