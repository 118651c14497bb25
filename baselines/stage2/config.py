"""Stage 2 configuration: the drill populations, expert selection and distillation.

Paper Section 3.3 and appendix "Training details": per drill a PBT population of MPO experts
acting in the NPMP latent space (5e9 env steps, 2.5e9 for follow), the best by fitness distilled
into a prior with four seeds (lowest KL after 1e6 gradient steps). Presets (``PRESETS``):
``default`` (scaled down for one machine: 4 feed-forward experts per drill), ``paper`` (the
paper's budgets, LSTM experts) and ``tiny`` (the end-to-end smoke run, about a minute);
``--tiny`` shrinks whichever is chosen (:func:`shrink`).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from baselines.league.pbt import PBTConfig, football_hyper_specs
from baselines.mpo.config import ENV_REWARD, MPOConfig, RewardChannel

#: Short drill names (file stems) -> registered Gymnasium ids.
DRILL_IDS = {
    "follow": "HumanoidFollow-v0",
    "dribble": "HumanoidDribble-v0",
    "shoot": "HumanoidShoot-v0",
    "kick_to_target": "HumanoidKickToTarget-v0",
}


#: What the experts optimise (``--channels``): ``paper``, the drill's shaping channels of the
#: appendix "Shaping Rewards" table as MPO reward channels, each with its own alpha and
#: gamma evolved by PBT (Sec. 3.1, 3.3); ``env``, the drill's scalar env reward alone with
#: only the learning rates evolved (the ablation; Stage 2's behaviour before issue 32).
CHANNEL_MODES = ("paper", "env")

#: Starting (alpha, gamma) of a channel the drill sums into its env reward (its
#: ``reward_terms``: the fitness channel, and shoot's velocity-ball-to-goal). The paper
#: publishes no values (its PBT tunes them); this project's choice is the env reward's own
#: weight and the discount of the single-channel experts before, so the paper preset starts
#: from the old objective.
REWARD_TERM_START = (1.0, 0.99)
#: Starting (alpha, gamma) of the other shaping channels (velocity player-to-ball, velocity
#: ball-to-target). Not in the paper either: our choice, a short-horizon nudge (football's
#: shaping discount 0.9, ``baselines.mpo.football``) at a tenth of the reward terms' weight,
#: since the velocities (m/s) are larger than the closeness terms (at most 1 per step).
SHAPING_START = (0.1, 0.9)


def drill_class(drill: str) -> type:
    """The env class of a drill (``DRILL_IDS``), e.g. ``drills.FollowEnv``."""
    if drill not in DRILL_IDS:
        raise ValueError(f"unknown drill {drill!r}; choose from {list(DRILL_IDS)}")
    import gymnasium as gym
    from gymnasium.envs.registration import load_env_creator

    import drills

    return load_env_creator(drills.DRILLS[gym.spec(DRILL_IDS[drill]).id])


def drill_channels(drill: str, mode: str = "paper") -> tuple[RewardChannel, ...]:
    """The MPO reward channels a drill expert optimises (``CHANNEL_MODES``).

    ``paper``: every channel the drill declares (``channels``: the rows of the appendix
    "Shaping Rewards" table for that drill, read from ``info["reward_<name>"]``), starting at
    ``REWARD_TERM_START`` for the drill's ``reward_terms`` and ``SHAPING_START`` otherwise.
    ``env``: one channel, the env's scalar reward (``ENV_REWARD``), alpha 1, gamma 0.99.
    """
    if mode not in CHANNEL_MODES:
        raise ValueError(f"channels must be one of {CHANNEL_MODES}, got {mode!r}")
    if mode == "env":
        return (RewardChannel(ENV_REWARD),)
    cls = drill_class(drill)
    return tuple(RewardChannel(name, *(REWARD_TERM_START if name in cls.reward_terms
                                       else SHAPING_START))
                 for name in cls.channels)


def drill_pbt_config(channels: Sequence[RewardChannel] = (), **rates: Any) -> PBTConfig:
    """theta^h of a drill expert (``baselines.league`` PBT, the specs Stage 3 uses,
    ``football_hyper_specs``): policy and critic learning rates (log-uniform in [1e-4, 1e-3]
    at the start, bounds [1e-5, 1e-2]) and, per channel of ``channels``, alpha (starting
    within a factor 2 of the channel's, bounds a factor 100) and gamma (starting within a
    factor 2 of its horizon 1 / (1 - gamma), bounds [0.5, 0.9999]); crossover, then
    multiplicative mutation clipped to the bounds. ``channels=()``: the learning rates alone
    (the ``env`` ablation). ``rates``: ``PBTConfig`` fields (e.g. ``mutation_rate``)."""
    return PBTConfig(specs=football_hyper_specs(tuple(channels)), **rates)


@dataclass
class PopulationConfig:
    """The per-drill population (paper Algorithm 1 in the drill setting, Sec. 3.3).

    Every member trains ``steps_per_round`` env steps per round (one *Eligible* period), is
    scored by its fitness (mean over ``eval_episodes`` of the episode's summed
    ``info["fitness"]``, deterministic policy; Section 3.3 "Fitness Measure"), then one
    evolution step of ``baselines.league.pbt.evolve``: the least fit member inherits a
    uniformly drawn other member's networks and ``Mutate(Crossover(theta_h))``.
    """

    size: int = 4
    rounds: int = 10
    steps_per_round: int = 5_000
    eval_episodes: int = 5
    # theta^h specs and evolution rates; None: the drill's (``Stage2Config.drill_setup``).
    pbt: PBTConfig | None = None
    evolve: bool = True  # False: independent seeds, best picked at the end.
    # Rounds of named drills, replacing ``rounds`` (the paper trains follow half as long).
    drill_rounds: dict[str, int] = field(default_factory=dict)

    def rounds_for(self, drill: str) -> int:
        return int(self.drill_rounds.get(drill, self.rounds))


@dataclass
class DistillConfig:
    """Distillation of the best expert into the drill prior (Eq. "Drill:Distillation").

    ``episodes`` rollouts of the expert (sampling its actions) give states; the prior, a
    feed-forward Gaussian on the reduced observation (``drills.PriorObservation``), minimises
    the mean KL(expert(.|h_t) || prior(.|o~_t)) over them with Adam, once per seed in
    ``seeds``; the lowest final loss is kept.
    """

    episodes: int = 20
    steps: int = 5_000
    batch_size: int = 256
    lr: float = 1e-3
    seeds: tuple[int, ...] = (0, 1, 2, 3)
    encoder_sizes: tuple[int, ...] = (256, 256)
    head_sizes: tuple[int, ...] = (256,)


@dataclass
class Stage2Config:
    """Everything Stage 2 needs; ``mpo`` holds the experts' MPO settings."""

    drills: tuple[str, ...] = tuple(DRILL_IDS)
    walker: str = "humanoid"
    env_overrides: dict[str, Any] = field(default_factory=dict)  # Drill config fields.
    mpo: MPOConfig = field(default_factory=lambda: MPOConfig(
        use_lstm=False, sequence_length=5, sequence_period=4, batch_size=32,
        replay_ratio=160.0, min_replay_size=1_000, policy_lr=3e-4, critic_lr=3e-4,
        target_update_period=20, epsilon_mean=1e-2, epsilon_stddev=1e-4, eval_every=0,
        checkpoint_every=0))
    population: PopulationConfig = field(default_factory=PopulationConfig)
    distill: DistillConfig = field(default_factory=DistillConfig)
    seed: int = 0
    # What the experts optimise (``CHANNEL_MODES``): the paper's shaping channels, or "env".
    channels: str = "paper"

    def __post_init__(self) -> None:
        if self.channels not in CHANNEL_MODES:
            raise ValueError(f"channels must be one of {CHANNEL_MODES}, got {self.channels!r}")
        unknown = [d for d in self.drills if d not in DRILL_IDS]
        if unknown:
            raise ValueError(f"unknown drills {unknown}; choose from {list(DRILL_IDS)}")
        if self.population.size < 1:
            raise ValueError("the population needs at least one member")

    def drill_setup(self, drill: str) -> tuple[MPOConfig, PopulationConfig]:
        """The drill's expert MPO config (its reward channels, ``drill_channels``, replacing
        ``mpo.channels``) and population config (its rounds; ``population.pbt``, else the
        drill's theta^h, ``drill_pbt_config``: learning rates plus, with the paper's
        channels, every channel's alpha and gamma)."""
        channels = drill_channels(drill, self.channels)
        pop = self.population
        pbt = pop.pbt or drill_pbt_config(channels if self.channels == "paper" else ())
        return (dataclasses.replace(self.mpo, channels=channels),
                dataclasses.replace(pop, rounds=pop.rounds_for(drill), pbt=pbt))

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


def default_config(**overrides: Any) -> Stage2Config:
    return Stage2Config(**overrides)


#: Env steps each member trains per PBT round in the paper preset: 16 members x 10 rounds x
#: 31.25e6 = 5e9 env steps per drill (follow: 5 rounds, 2.5e9).
PAPER_STEPS_PER_ROUND = 31_250_000


def paper_config(**overrides: Any) -> Stage2Config:
    """The paper's Stage 2 (Sec. 3.3, 4 "Training details"): per drill a PBT population of LSTM
    MPO experts (the general agent of Sec. 3.1, appendix "Agent Architecture") in the NPMP
    latent space for 5e9 env steps (follow 2.5e9), the best by final fitness distilled with
    four seeds for 1e6 gradient steps each. The paper does not state the drill population's
    size; 16 (its football population) is our choice."""
    size, steps = 16, PAPER_STEPS_PER_ROUND
    kw: dict[str, Any] = dict(
        mpo=MPOConfig(use_lstm=True, eval_every=0, checkpoint_every=0),
        population=PopulationConfig(size=size, rounds=10, steps_per_round=steps,
                                    eval_episodes=10, drill_rounds={"follow": 5}),
        distill=DistillConfig(episodes=1_000, steps=1_000_000, seeds=(0, 1, 2, 3)),
    )
    kw.update(overrides)
    return Stage2Config(**kw)


def shrink(config: Stage2Config) -> Stage2Config:
    """``config`` at smoke scale: 2 members, 2 short rounds, 1-second episodes, tiny networks,
    keeping its drills, walker and whether the experts are recurrent."""
    mpo = MPOConfig(
        use_lstm=config.mpo.use_lstm, lstm_size=16, encoder_sizes=(32, 32),
        policy_head_sizes=(32,), critic_head_sizes=(32, 32), sequence_length=4,
        sequence_period=3, batch_size=8, replay_ratio=16.0, min_replay_size=30, num_samples=6,
        init_temperature=1.0, target_update_period=10, eval_every=0, checkpoint_every=0,
        replay_capacity=2_000)
    return dataclasses.replace(
        config, env_overrides={**config.env_overrides, "time_limit": 1.0}, mpo=mpo,
        population=PopulationConfig(size=2, rounds=2, steps_per_round=40, eval_episodes=1),
        distill=DistillConfig(episodes=1, steps=30, batch_size=32, seeds=(0, 1),
                              encoder_sizes=(32, 32), head_sizes=(32,)))


def tiny_config(preset: str = "default", **overrides: Any) -> Stage2Config:
    """End-to-end smoke run of ``preset`` (:func:`shrink`): 2 members, 2 short rounds."""
    return dataclasses.replace(shrink(PRESETS[preset]()), **overrides)


PRESETS = {"default": default_config, "paper": paper_config, "tiny": tiny_config}
