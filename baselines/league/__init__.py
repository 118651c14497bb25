"""The outer loop of the paper: population-based training, the self-play league and Elo.

Paper: Algorithm 1 and Sec. 3.1 (PBT), Sec. 3.4 (football population, Nash-averaging
fitness), appendix "Multi-Agent Population Fitness Measure", Sec. 4.2 (Elo against
evaluators). NumPy/SciPy modules (``pbt``, ``payoff``, ``elo``) import without torch; the
population members (``agent``) and the football league loop (``baselines.stage3``) need
the ``train`` extra.
"""

from baselines.league.elo import EloTable, elo_update, expected_score, top_k
from baselines.league.payoff import PayoffTable, max_entropy_nash, nash_averaging
from baselines.league.pbt import (
    HyperSpec,
    PBTConfig,
    crossover,
    eligible,
    evolve,
    football_hyper_specs,
    mutate,
    sample_hyperparameters,
    select,
)

__all__ = [
    "EloTable",
    "HyperSpec",
    "PBTConfig",
    "PayoffTable",
    "crossover",
    "elo_update",
    "eligible",
    "evolve",
    "expected_score",
    "football_hyper_specs",
    "max_entropy_nash",
    "mutate",
    "nash_averaging",
    "sample_hyperparameters",
    "select",
    "top_k",
]
