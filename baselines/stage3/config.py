"""Stage 3 configuration: the football population (paper Sec. 3.4, 4.1, 4.2, 7).

One dataclass with every knob of the league loop, and presets (:data:`PRESET_NOTES` says
which paper setting or ablation each is):

* ``paper``: the paper's system (Sec. 3.4, 4.1-4.2): 2v2 humanoids acting in the latent space
  of the shipped NPMP decoder, regularised to the humanoid drill priors (the shipped ones
  when the package has them, else those given with ``priors``), population 16, 45 s training
  and 90 s evaluation matches, LSTM agents, a held-out humanoid evaluator pool;
* ``boxhead`` (the default): a 90-minute BoxHead 1v1 run on 2 CPUs: raw actions, no priors,
  feed-forward agents, retuned channels: the paper's "no NPMP" and "no priors" ablations on
  another body;
* ``tiny``: ``boxhead`` shrunk to CI scale (``shrink``). ``--tiny`` shrinks whichever preset
  is chosen, keeping its body, action space, priors and evaluators (``tiny(preset="paper")``
  is a CI-sized paper setup).

Ablations of Sec. 7 ("Ablation Study") are named channel / prior settings applied on top of
any preset (:data:`ABLATIONS`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

from baselines.league.payoff import PAIR_DECAY
from baselines.league.pbt import PBTConfig, football_hyper_specs
from baselines.mpo.config import RewardChannel
from baselines.mpo.football import FOOTBALL_CHANNELS
from football_env.constants import EVALUATION_TIME_LIMIT, TRAINING_TIME_LIMIT

#: Sec. 7 ablations: which reward channels the agents optimise and whether priors are used.
#: ``full``: sparse game rewards + the two dense shaping channels, drill priors when given.
#: ``sparse``: scoring / conceding only. ``no_priors``: shaping but lambda = 0, i.e. no
#: prior-KL term at all (neither drill priors nor ``regularise_to``; giving either is an
#: error).
#: ``coordination``: full + the extra coordination shaping (territory, passing velocity).
ABLATIONS: dict[str, dict[str, Any]] = {
    "full": {"channels": FOOTBALL_CHANNELS, "use_priors": True},
    "sparse": {"channels": FOOTBALL_CHANNELS[:2], "use_priors": True},
    "no_priors": {"channels": FOOTBALL_CHANNELS, "use_priors": False},
    "coordination": {
        "channels": FOOTBALL_CHANNELS + (
            RewardChannel("territory", alpha=0.01, gamma=0.9),
            RewardChannel("vel_ball_to_teammate_after_kick", alpha=0.01, gamma=0.9),
        ),
        "use_priors": True,
    },
}


#: Bounds of the size-like settings, checked before anything is allocated (a config.json
#: from elsewhere cannot ask for a million agents): PBT needs at least 2 agents; the paper's
#: populations are 16-32.
SIZE_BOUNDS: dict[str, tuple[int, int]] = {
    "population": (2, 256), "team_size": (1, 11), "matches_per_worker": (1, 1024),
    "eval_matches": (1, 100_000), "max_snapshots": (0, 1000), "max_past_opponents": (1, 1000),
    "checkpoint_every_matches": (1, 10**9), "snapshot_every_evals": (0, 10**9),
}


@dataclass
class Stage3Config:
    """Everything one Stage 3 run needs (saved as ``config.json`` in the workdir)."""

    # --- Population and budget.
    walker: str = "boxhead"
    walker_version: str | None = None  # None: the env's default (the decoder's with --decoder)
    team_size: int = 1
    population: int = 4
    minutes: float = 90.0  # wall-clock budget, summed over resumed runs
    max_env_steps: int = 0  # 0: no limit (all players of all agents counted)
    ablation: str = "full"
    seed: int = 0
    preset: str = "custom"  # the preset that made this config (PRESET_NOTES), recorded

    # --- Matches (Sec. 2: training matches last 45 s; evaluation 90 s).
    train_time_limit: float = TRAINING_TIME_LIMIT
    eval_time_limit: float = EVALUATION_TIME_LIMIT
    eval_matches: int = 64  # per agent per evaluation round, cycling through the pool
    # Training matches a worker plays at once in one vector env (baselines.league.batch).
    matches_per_worker: int = 1
    eval_every_steps: int = 200_000  # env steps between evaluation rounds
    evaluators: tuple[str, ...] = ()  # empty: every built-in evaluator for the walker
    snapshot_every_evals: int = 2  # freeze the top agent into the pool every k rounds (0: never)
    max_snapshots: int = 4
    # Share of training matches whose away team is a frozen earlier agent instead of a
    # population member (fictitious self-play, as AlphaStar's league and OpenAI Five's past
    # selves; not in the paper, whose matchmaking stays within the population: 0 there).
    # The top agent is frozen at every evaluation round, the first before any training;
    # these opponents only train the home side and stay out of the payoff matrix and of
    # the evaluator pool.
    past_opponents: float = 0.0
    max_past_opponents: int = 16  # the most recent are kept
    # Share of training matches whose away team is one of ``training_bots`` (built-in
    # evaluators: scripted bots, ``random``, shipped teams), drawn uniformly; drawn after
    # and taking precedence over ``past_opponents``. Not in the paper (0 there). Like past
    # opponents they only train the home side and stay out of the payoff matrix; being
    # trained against, they leave the held-out evaluator pool (an error if named there).
    bot_opponents: float = 0.0
    training_bots: tuple[str, ...] = ()

    # --- League bookkeeping.
    payoff_decay: float = PAIR_DECAY  # per match of the pair (baselines.league.payoff)
    elo_k: float = 16.0
    checkpoint_every_matches: int = 1
    checkpoint_replay: bool = True

    # --- Outer loop (PBT) and inner loop (MPO overrides on top of the preset network).
    eligible_steps: int = 500_000
    mutation_scale: float = 0.2
    crossover_rate: float = 0.5
    mutation_rate: float = 0.5
    lr_range: tuple[float, float] = (1e-4, 1e-3)  # initial policy / critic learning rates
    # Starting alpha / gamma of named reward channels, replacing the ablation's defaults
    # (PBT then samples around them and mutates them), e.g. {"scoring": {"alpha": 3.0}}.
    channel_settings: dict[str, dict[str, float]] = field(default_factory=dict)
    mpo: dict[str, Any] = field(default_factory=dict)

    # --- Priors and generations (Sec. 3.4, 4.1).
    # NPMP decoder: act in its latent space (humanoid). A file, or the name of a decoder
    # shipped in wrappers/data (e.g. "npmp_decoder_2019"), so config.json stays portable.
    decoder: str | None = None
    priors: tuple[str, ...] = ()  # drill prior files from Stage 2
    regularise_to: str | None = None  # snapshot of the best 1st-generation agent, or a teacher
    prior_lambda_range: tuple[float, float] = (1e-3, 1e-1)  # initial prior-KL weight lambda
    generation: int = 1

    def __post_init__(self) -> None:
        for name, (low, high) in SIZE_BOUNDS.items():
            value = getattr(self, name)
            if not isinstance(value, int) or isinstance(value, bool) or not low <= value <= high:
                raise ValueError(f"{name} must be an integer in [{low}, {high}], got {value!r}")
        if self.ablation not in ABLATIONS:
            raise ValueError(f"unknown ablation {self.ablation!r}; choose from {list(ABLATIONS)}")
        for share in ("past_opponents", "bot_opponents"):
            if not 0.0 <= getattr(self, share) <= 1.0:
                raise ValueError(f"{share} is a share of the training matches, in [0, 1]; "
                                 f"got {getattr(self, share)!r}")
        self.training_bots = tuple(self.training_bots)
        if self.bot_opponents > 0 and not self.training_bots:
            raise ValueError("bot_opponents > 0 needs training_bots (e.g. ['chaser_shooter', "
                             "'defender'])")
        if self.training_bots:
            from baselines.league.evaluators import available_evaluators

            known = available_evaluators(self.walker, self.team_size)
            unknown = [b for b in self.training_bots if b not in known]
            if unknown:
                raise ValueError(f"training_bots {unknown} are not built-in evaluators for "
                                 f"walker {self.walker!r} in teams of {self.team_size}; "
                                 f"choose from {known}")
        shared = sorted(self.shaping_policies() & set(self.evaluators))
        if shared:
            raise ValueError(f"{shared} shape training (training_bots, or the teacher of "
                             "regularise_to) and cannot be evaluators: the evaluator pool is "
                             "held out (never trained against)")
        if self.walker not in ("boxhead", "humanoid"):
            raise ValueError(f"walker must be 'boxhead' or 'humanoid', got {self.walker!r}")
        self.evaluators = tuple(self.evaluators)
        self.priors = tuple(self.priors)
        if not self.use_prior_kl and (self.priors or self.regularise_to):
            raise ValueError(f"ablation {self.ablation!r} sets lambda = 0 (no prior-KL term), "
                             "so priors / regularise_to contradict it; drop them or choose "
                             "another ablation")
        if self.decoder and self.walker != "humanoid":
            raise ValueError(f"an NPMP decoder drives the humanoid; walker is {self.walker!r}")
        self.lr_range = (float(self.lr_range[0]), float(self.lr_range[1]))
        low, high = (float(x) for x in self.prior_lambda_range)
        if not 1e-5 <= low <= high <= 10.0:
            raise ValueError(f"prior_lambda_range must be 1e-5 <= low <= high <= 10, got "
                             f"{self.prior_lambda_range!r}")
        self.prior_lambda_range = (low, high)
        names = {c.name for c in ABLATIONS[self.ablation]["channels"]}
        unknown = sorted(set(self.channel_settings) - names)
        if unknown:
            raise ValueError(f"channel_settings names channels {unknown} that the "
                             f"{self.ablation!r} ablation does not use; it has {sorted(names)}")
        for name, setting in self.channel_settings.items():
            if set(setting) - {"alpha", "gamma"}:
                raise ValueError(f"channel_settings[{name!r}] may set 'alpha' and 'gamma', "
                                 f"got {sorted(setting)}")
            if not setting.get("alpha", 1.0) > 0 or not 0 < setting.get("gamma", 0.5) < 1:
                raise ValueError(f"channel_settings[{name!r}]: alpha must be positive and "
                                 f"gamma in (0, 1), got {setting}")

    @property
    def channels(self) -> tuple[RewardChannel, ...]:
        return tuple(dataclasses.replace(c, **{k: float(v) for k, v in
                                               self.channel_settings.get(c.name, {}).items()})
                     for c in ABLATIONS[self.ablation]["channels"])

    def shaping_policies(self) -> set[str]:
        """Built-in policies training is shaped by, kept out of the evaluator pool: the
        training bots and the teacher a ``regularise_to`` teacher prior was distilled from."""
        from baselines.stage3.teacher import teacher_of

        return {*self.training_bots, *filter(None, [teacher_of(self.regularise_to)])}

    @property
    def use_prior_kl(self) -> bool:
        """Whether the ablation has a prior-KL term (lambda > 0) at all."""
        return bool(ABLATIONS[self.ablation]["use_priors"])

    @property
    def use_priors(self) -> bool:
        """Whether drill priors regularise the agents (the ablation allows it, some given)."""
        return self.use_prior_kl and bool(self.priors)

    def num_priors(self) -> int:
        return (len(self.priors) if self.use_priors else 0) + int(
            self.use_prior_kl and self.regularise_to is not None)

    def missing_priors(self) -> str | None:
        """The one-line reason this config cannot be the paper's system, or None: the paper
        preset with the prior-KL on, but no drill priors given and none shipped."""
        if (self.preset.startswith("paper") and self.use_prior_kl and not self.priors
                and not self.regularise_to):
            return ("--preset paper: no humanoid drill priors ship with this package "
                    "(baselines/stage2/data) and none were given; pass --priors "
                    "DIR/priors/*.safetensors from `python -m baselines.stage2 [--tiny] "
                    "--workdir DIR`, or --ablation no_priors to train without them")
        return None

    def decoder_file(self) -> str | None:
        """The NPMP decoder's file: ``decoder`` itself, or the shipped decoder of that name."""
        from pathlib import Path

        if not self.decoder:
            return None
        from wrappers.npmp import SHIPPED_DECODERS, shipped_decoder_path

        for version, file in SHIPPED_DECODERS.items():
            if self.decoder == Path(file).stem:
                return str(shipped_decoder_path(version))
        if not Path(self.decoder).is_file():
            shipped = [Path(f).stem for f in SHIPPED_DECODERS.values()]
            raise FileNotFoundError(f"decoder {self.decoder!r} is neither a file nor a shipped "
                                    f"decoder ({shipped})")
        return self.decoder

    def pbt(self) -> PBTConfig:
        return PBTConfig(specs=football_hyper_specs(self.channels, self.num_priors(),
                                                    self.mutation_scale, self.lr_range,
                                                    self.prior_lambda_range),
                         eligible_steps=self.eligible_steps, crossover_rate=self.crossover_rate,
                         mutation_rate=self.mutation_rate)

    def env_kwargs(self, evaluation: bool = False) -> dict[str, Any]:
        kw: dict[str, Any] = {"team_size": self.team_size, "walker": self.walker,
                              "time_limit": self.eval_time_limit if evaluation
                              else self.train_time_limit}
        if self.walker_version is not None:
            kw["walker_version"] = self.walker_version
        return kw

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> Stage3Config:
        return cls(**d)


#: Small feed-forward MPO for BoxHead on a few CPU cores.
BOXHEAD_MPO: dict[str, Any] = dict(
    use_lstm=False, encoder_sizes=(64, 64), policy_head_sizes=(64,), critic_head_sizes=(64, 64),
    player_encoder_sizes=(32,), attention_heads=2, attention_dim=16, sequence_length=5,
    sequence_period=4, batch_size=32, replay_ratio=32.0, min_replay_size=2_000,
    replay_capacity=20_000, policy_lr=3e-4, critic_lr=3e-4, target_update_period=50,
    epsilon_mean=5e-2, epsilon_stddev=1e-4, num_samples=10, init_temperature=1.0,
    # Out-of-bounds penalty bound 20x Acme's 1e-3: with 1e-3 the trained means drifted outside
    # the action box and stayed pinned there (docs/league.md, "their means saturate").
    epsilon_penalty=0.02,
)

#: Smallest networks and batches (CI).
TINY_MPO: dict[str, Any] = dict(
    BOXHEAD_MPO, encoder_sizes=(16, 16), policy_head_sizes=(16,), critic_head_sizes=(16, 16),
    player_encoder_sizes=(8,), attention_dim=8, batch_size=4, replay_ratio=4.0,
    min_replay_size=40, replay_capacity=2_000, num_samples=4,
)


def boxhead(**overrides: Any) -> Stage3Config:
    """Default: a BoxHead 1v1 population of 4 on 2 CPUs (short matches, small networks).

    Starting points measured on 2 CPUs (``docs/league.md``, "Measured"):

    * one agent trained against the random evaluator for 6 minutes: football's defaults
      (shaping weights 0.01, learning rates 1e-4..1e-3, mean trust region 0.01) moved it
      *away* from the ball for its first ~11k env steps (closest-velocity-to-ball return -76
      to -259 per 15 s match; our reading, not tested: the sparse channels' untrained critic
      heads, weighted 1, outweigh the shaping heads) and reached 100-300 by 25k; shaping
      weights 1, learning rates 1e-3 and a trust region of 0.05 reached +780 by 22k steps;
    * a 90-minute population with both shaping weights 1 and football's short shaping
      discounts (0.8-0.95) learnt to chase the ball but pushed it anywhere (Elo flat around
      the random anchor); a long-horizon ball-to-goal channel (gamma 0.99) with the
      ball-chasing weight at 0.3 and scoring at 3 was the better of two 25-minute single-
      agent probes (3-0 in goals against random over 12 matches of 90 s);
    * four training matches per worker at once (``matches_per_worker``): 1.29x the env
      steps/s of one match per round (``benchmarks/trainer_speed.py``, README "Speed");
    * out-of-bounds penalty bound ``epsilon_penalty`` 0.02 (``BOXHEAD_MPO``): with Acme's
      1e-3 the eighth population's top agent kept its kick mean pinned near -2.8 (outside
      the box on 99 / 30 / 100 % of steps), with 0.05 a probe's means stopped varying with
      the state, with 0.02 the ninth population's top agent is outside on 40 / 23 / 19 %
      with spread 0.5-0.6 and beat random over 64 matches (+0.094, [+0.020, +0.167]);
    * training matches of the paper's 45 s (Sec. 2, "Episodes ... training matches last 45
      seconds"; 15 s before issue 31): the 15 s agents froze in the later part of 90 s
      matches, in positions (near a line, a post, a locked opponent) that matches ending
      at 15 s rarely reach. The observations carry no clock and the time limit is a
      truncation that bootstraps, so a longer match changes only which states are
      trained on (docs/league.md, "Training match length").
    """
    return _build(_boxhead_settings(), overrides)


def _build(settings: dict[str, Any], overrides: dict[str, Any]) -> Stage3Config:
    """A preset's config: ``overrides`` replace ``settings``; the preset's own channel
    settings apply to the channels the chosen ablation has (e.g. ``sparse`` drops the
    shaping channels' settings), explicit ``channel_settings`` must all fit it."""
    kw = {**settings, **overrides}
    if "channel_settings" not in overrides:
        names = {c.name for c in ABLATIONS[kw.get("ablation", "full")]["channels"]} \
            if kw.get("ablation", "full") in ABLATIONS else set()
        kw["channel_settings"] = {k: v for k, v in kw.get("channel_settings", {}).items()
                                  if k in names}
    return Stage3Config(**kw)


def _boxhead_settings() -> dict[str, Any]:
    return dict(
        preset="boxhead", train_time_limit=TRAINING_TIME_LIMIT, eval_time_limit=30.0,
        eval_matches=8,
        eval_every_steps=60_000, eligible_steps=40_000, lr_range=(5e-4, 2e-3),
        matches_per_worker=4,
        channel_settings={"scoring": {"alpha": 3.0},
                          "closest_velocity_to_ball": {"alpha": 0.3, "gamma": 0.9},
                          "velocity_ball_to_goal": {"alpha": 1.0, "gamma": 0.99}},
        mpo=dict(BOXHEAD_MPO),
    )


#: The decoder the paper preset acts through: shipped with the package (``wrappers/data``).
PAPER_DECODER = "npmp_decoder_2019"


def _paper_settings() -> dict[str, Any]:
    from baselines.stage2.shipped import shipped_drill_priors

    return dict(
        preset="paper", walker="humanoid", team_size=2, population=16,
        minutes=6 * 7 * 24 * 60.0, train_time_limit=TRAINING_TIME_LIMIT,
        eval_time_limit=EVALUATION_TIME_LIMIT, eval_matches=64, eval_every_steps=50_000_000,
        eligible_steps=100_000_000, mpo={}, decoder=PAPER_DECODER,
        priors=tuple(str(p) for p in shipped_drill_priors(PAPER_DECODER)),
        # The held-out humanoid pool (baselines.league.humanoid_pool), not rolling snapshots
        # of the population's own top agent (which would make Elo self-referential).
        snapshot_every_evals=0,
    )


def paper(**overrides: Any) -> Stage3Config:
    """The paper's system (Sec. 3.4, 4.1-4.2): 2v2 humanoids acting through the shipped NPMP
    decoder (``PAPER_DECODER``), regularised to the humanoid drill priors (shipped ones when
    the package has them, else ``priors=``; ``python -m baselines.stage3`` says in one line
    when there are none), 16 agents, 45 s training matches, 64 evaluation matches of 90 s
    against the held-out humanoid pool, LSTM agents with the MPOConfig defaults."""
    return _build(_paper_settings(), overrides)


#: What ``shrink`` sets: CI scale (seconds-long matches, a few evaluation matches).
TINY_SETTINGS: dict[str, Any] = dict(
    population=3, minutes=2.0, max_env_steps=1_200, train_time_limit=1.0, eval_time_limit=1.0,
    eval_matches=2, eval_every_steps=400, eligible_steps=300, snapshot_every_evals=1,
    max_snapshots=2, payoff_decay=0.95, matches_per_worker=1,
)


def shrink(settings: dict[str, Any]) -> dict[str, Any]:
    """A preset's settings at CI scale: :data:`TINY_SETTINGS` budgets and :data:`TINY_MPO`
    networks, keeping the preset's body, team size, action space (decoder), priors,
    channels, evaluators and whether the agents are recurrent (then with a 16-unit LSTM);
    a preset without rolling snapshots keeps none."""
    mpo = dict(settings.get("mpo", {}))
    use_lstm = bool(mpo.get("use_lstm", True))
    out = {**settings, **TINY_SETTINGS,
           "mpo": {**TINY_MPO, "use_lstm": use_lstm, **({"lstm_size": 16} if use_lstm else {})}}
    if settings.get("snapshot_every_evals") == 0:
        out["snapshot_every_evals"] = 0
    return out


def tiny(preset: str = "boxhead", **overrides: Any) -> Stage3Config:
    """``preset`` at CI scale (``shrink``): 3 agents, 1 s matches, a few evaluation matches; a
    BoxHead run takes seconds, a paper one (humanoids, decoder, LSTM) about a minute."""
    settings = shrink(PRESET_SETTINGS[preset]())
    settings["preset"] = f"{preset}+tiny"
    return _build(settings, overrides)


PRESET_SETTINGS = {"boxhead": _boxhead_settings, "paper": _paper_settings}
PRESETS = {"tiny": tiny, "boxhead": boxhead, "paper": paper}
#: Which paper setting each preset is (``--help``, docs/fidelity.md).
PRESET_NOTES = {
    "paper": "the paper's system: 2v2 humanoids in the shipped NPMP decoder's latent space, "
             "drill-prior KL, population 16, LSTM agents, held-out humanoid evaluators",
    "boxhead": "quick default: BoxHead 1v1, population 4, feed-forward, no priors, retuned "
               "channels = the paper's 'no NPMP' + 'no priors' ablations on another body",
    "tiny": "boxhead at CI scale (same as --preset boxhead --tiny)",
}
