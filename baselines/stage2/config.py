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
from dataclasses import dataclass, field
from typing import Any

from baselines.league.pbt import HyperSpec, PBTConfig
from baselines.mpo.config import MPOConfig

#: Short drill names (file stems) -> registered Gymnasium ids.
DRILL_IDS = {
    "follow": "HumanoidFollow-v0",
    "dribble": "HumanoidDribble-v0",
    "shoot": "HumanoidShoot-v0",
    "kick_to_target": "HumanoidKickToTarget-v0",
}


def drill_pbt_config() -> PBTConfig:
    """theta^h of a drill expert: its policy and critic learning rates (``baselines.league``
    PBT: log-uniform initial values, crossover, multiplicative mutation within bounds)."""
    return PBTConfig(specs=(HyperSpec("policy_lr", 1e-4, 1e-3, 1e-5, 1e-2),
                            HyperSpec("critic_lr", 1e-4, 1e-3, 1e-5, 1e-2)))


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
    pbt: PBTConfig = field(default_factory=drill_pbt_config)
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

    def __post_init__(self) -> None:
        unknown = [d for d in self.drills if d not in DRILL_IDS]
        if unknown:
            raise ValueError(f"unknown drills {unknown}; choose from {list(DRILL_IDS)}")
        if self.population.size < 1:
            raise ValueError("the population needs at least one member")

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
