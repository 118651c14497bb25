"""PBT subroutines of Algorithm 1: eligibility, selection, crossover, mutation bounds."""

from __future__ import annotations

import numpy as np
import pytest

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
from baselines.mpo.football import FOOTBALL_CHANNELS


def _config(**kw) -> PBTConfig:
    return PBTConfig(specs=football_hyper_specs(FOOTBALL_CHANNELS, num_priors=4), **kw)


def test_eligible_counts_steps_since_the_last_evolution():
    cfg = _config(eligible_steps=100)
    assert not eligible(99, cfg)
    assert eligible(100, cfg)


def test_select_picks_the_minimum_fitness_child_and_a_uniform_other_parent():
    rng = np.random.default_rng(0)
    fitness = [0.5, 0.2, 0.5, 0.4]
    parents = []
    for _ in range(2000):
        child, parent = select(fitness, rng)
        assert child == 1
        parents.append(parent)
    counts = np.bincount(parents, minlength=4)
    assert counts[1] == 0
    np.testing.assert_allclose(counts[[0, 2, 3]] / 2000, 1 / 3, atol=0.05)
    with pytest.raises(ValueError, match="at least 2"):
        select([0.1], rng)


def test_select_breaks_ties_at_random_and_skips_an_equally_fit_population():
    rng = np.random.default_rng(0)
    children = [select([0.2, 0.5, 0.2, 0.5], rng)[0] for _ in range(400)]
    assert set(children) == {0, 2} and 150 < children.count(0) < 250
    assert select([0.5, 0.5, 0.5], rng) is None
    assert select([0.5, 0.5 - 1e-9, 0.5], rng) is None  # a solver's rounding is a tie
    assert evolve([0.5, 0.5], [{"policy_lr": 1e-3}] * 2, _config(), rng) is None


def test_initial_samples_lie_in_the_initial_ranges():
    cfg = _config()
    rng = np.random.default_rng(1)
    for _ in range(50):
        theta = sample_hyperparameters(cfg, rng)
        assert set(theta) == {s.name for s in cfg.specs}
        for s in cfg.specs:
            assert s.init_low - 1e-12 <= theta[s.name] <= s.init_high + 1e-12
    assert {"alpha/scoring", "gamma/scoring", "beta/3", "lambda", "policy_lr"} <= set(theta)


def test_crossover_takes_each_value_from_child_or_parent():
    cfg = _config(crossover_rate=0.5)
    rng = np.random.default_rng(2)
    child = sample_hyperparameters(cfg, rng)
    parent = {k: v * 1.5 for k, v in child.items()}
    mixed = crossover(child, parent, cfg, rng)
    assert all(mixed[k] in (child[k], parent[k]) for k in child)
    assert any(mixed[k] == parent[k] for k in child) and any(mixed[k] == child[k] for k in child)
    assert crossover(child, parent, _config(crossover_rate=1.0), rng) == parent
    assert crossover(child, parent, _config(crossover_rate=0.0), rng) == child


def test_mutation_stays_within_bounds_and_within_its_scale():
    spec = HyperSpec("lr", 1e-4, 1e-3, 1e-5, 2e-3, "log", scale=0.2)
    gamma = HyperSpec("gamma", 0.9, 0.99, 0.5, 0.995, "log1m", scale=0.2)
    cfg = PBTConfig(specs=(spec, gamma), mutation_rate=1.0)
    rng = np.random.default_rng(3)
    theta = {"lr": 1.9e-3, "gamma": 0.99}
    for _ in range(500):
        new = mutate(theta, cfg, rng)
        assert 1e-5 <= new["lr"] <= 2e-3 and 0.5 <= new["gamma"] <= 0.995
        assert 0.8 * theta["lr"] - 1e-12 <= new["lr"] <= 2e-3
        # The horizon 1 / (1 - gamma) changes by at most the scale.
        assert 0.8 * 0.01 - 1e-12 <= 1 - new["gamma"] <= 1.2 * 0.01 + 1e-12
    repeated = theta
    for _ in range(200):  # a random walk never leaves the bounds
        repeated = mutate(repeated, cfg, rng)
        assert 1e-5 <= repeated["lr"] <= 2e-3 and 0.5 <= repeated["gamma"] <= 0.995
    assert mutate(theta, PBTConfig(specs=(spec, gamma), mutation_rate=0.0), rng) == theta


def test_spec_validation_names_the_problem():
    with pytest.raises(ValueError, match="low > 0"):
        HyperSpec("x", 0.0, 1.0, 0.0, 1.0, "log")
    with pytest.raises(ValueError, match="init_low"):
        HyperSpec("x", 2.0, 1.0, 0.1, 3.0)
    with pytest.raises(KeyError, match="no HyperSpec"):
        mutate({"unknown": 1.0}, _config(), np.random.default_rng(0))


def test_evolve_returns_a_mutated_crossover_for_the_weakest_agent():
    cfg = _config(crossover_rate=1.0, mutation_rate=0.0)
    rng = np.random.default_rng(4)
    thetas = [sample_hyperparameters(cfg, rng) for _ in range(3)]
    child, parent, theta = evolve([0.5, 0.5, 0.1], thetas, cfg, rng)
    assert child == 2 and parent in (0, 1) and theta == thetas[parent]


def test_config_round_trips_through_a_dict():
    cfg = _config(eligible_steps=7)
    assert PBTConfig.from_dict(cfg.to_dict()) == cfg
