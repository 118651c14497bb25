"""Stage 2 experts on the paper's shaping channels: per-channel alpha / gamma in theta^h."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from baselines.mpo.config import ENV_REWARD  # noqa: E402
from baselines.stage2 import population as population_module  # noqa: E402
from baselines.stage2.cli import main  # noqa: E402
from baselines.stage2.config import (  # noqa: E402
    DRILL_IDS,
    REWARD_TERM_START,
    SHAPING_START,
    default_config,
    drill_channels,
    drill_class,
    paper_config,
    tiny_config,
)
from baselines.stage2.population import Population, episode_fitness  # noqa: E402
from baselines.stage2.run import make_drill_env  # noqa: E402


def test_paper_channels_are_the_drills_shaping_channels() -> None:
    for drill in DRILL_IDS:
        cls = drill_class(drill)
        channels = drill_channels(drill)
        assert [c.name for c in channels] == list(cls.channels)
        assert cls.fitness_channel in cls.reward_terms
        for c in channels:
            start = REWARD_TERM_START if c.name in cls.reward_terms else SHAPING_START
            assert (c.alpha, c.gamma) == start
        mpo, pop = tiny_config(walker="boxhead").drill_setup(drill)
        assert mpo.channels == channels
        names = {s.name for s in pop.pbt.specs}
        assert names == {"policy_lr", "critic_lr", *(f"{k}/{c.name}" for c in channels
                                                     for k in ("alpha", "gamma"))}
    assert {c.name for c in drill_channels("shoot")} == {
        "scoring", "velocity_ball_to_goal", "velocity_player_to_ball"}
    for preset in (default_config(), paper_config(), tiny_config("paper")):
        assert preset.channels == "paper"
        assert preset.drill_setup("follow")[0].channels == drill_channels("follow")
    mpo, pop = tiny_config(walker="boxhead", channels="env").drill_setup("shoot")
    assert [c.name for c in mpo.channels] == [ENV_REWARD]
    assert sorted(s.name for s in pop.pbt.specs) == ["critic_lr", "policy_lr"]
    with pytest.raises(ValueError, match="channels must be one of"):
        tiny_config(channels="shaping")


def _population(folder, channels="paper", **pbt):
    config = tiny_config(walker="boxhead", channels=channels)
    mpo, pop = config.drill_setup("dribble")
    if pbt:
        pop = replace(pop, pbt=replace(pop.pbt, **pbt))
    env = make_drill_env("dribble", config, None)
    return Population(env, mpo, pop, folder, seed=3), pop


def _assert_applied(trainer, theta) -> None:
    """The member's learner optimises exactly ``theta``'s channel weights, discounts, lrs."""
    channels = trainer.config.channels
    np.testing.assert_allclose(trainer.learner.alphas.numpy(),
                               [theta[f"alpha/{c.name}"] for c in channels], rtol=1e-6)
    np.testing.assert_allclose(trainer.learner.gammas.numpy(),
                               [theta[f"gamma/{c.name}"] for c in channels], rtol=1e-6)
    assert trainer.learner.policy_opt.param_groups[0]["lr"] == theta["policy_lr"]
    assert trainer.learner.critic_opt.param_groups[0]["lr"] == theta["critic_lr"]


@pytest.mark.filterwarnings("ignore:.*written mid-episode:RuntimeWarning")
def test_members_carry_channels_and_evolve_them_within_bounds(tmp_path, monkeypatch) -> None:
    population, pop = _population(tmp_path, mutation_rate=1.0, crossover_rate=0.0)
    names = [c.name for c in drill_channels("dribble")]
    thetas = [dict(h) for h in population.state["hypers"]]
    assert thetas[0] != thetas[1]  # sampled per member
    for trainer, theta in zip(population.members, thetas, strict=True):
        assert [c.name for c in trainer.config.channels] == names
        assert trainer.learner.critic.out.out_features == len(names)  # one head per channel
        _assert_applied(trainer, theta)
    # Member 1 fitter: member 0 inherits its networks and a mutated copy of its own theta^h.
    monkeypatch.setattr(population_module, "episode_fitness",
                        lambda trainer, *a, **k: float(population.members.index(trainer)))
    population.run_round()
    (event,) = population.state["events"]
    assert (event["child"], event["parent"]) == (0, 1)
    child = population.state["hypers"][0]
    assert population.state["hypers"][1] == thetas[1]
    spec = pop.pbt.spec
    assert set(child) == set(spec)
    assert all(child[k] != thetas[0][k] for k in child)  # mutation_rate 1: all perturbed
    assert all(spec[k].low <= v <= spec[k].high for k, v in child.items())
    _assert_applied(population.members[0], child)
    torch.testing.assert_close(population.members[0].learner.critic.state_dict(),
                               population.members[1].learner.critic.state_dict())
    saved = json.loads((tmp_path / "population.json").read_text())
    assert saved["hypers"] == population.state["hypers"] and saved["round"] == 1
    # Resume: the members come back with the evolved theta^h (and the child's checkpoint,
    # written with it, loads: its config matches).
    resumed, _ = _population(tmp_path, mutation_rate=1.0, crossover_rate=0.0)
    assert resumed.state["hypers"] == population.state["hypers"]
    for trainer, theta in zip(resumed.members, resumed.state["hypers"], strict=True):
        _assert_applied(trainer, theta)
    assert resumed.members[0].counters.env_steps == population.members[0].counters.env_steps
    other = replace(resumed.members[0].config, channels=drill_channels("shoot"))
    with pytest.raises(ValueError, match="reward channels .* differ from the learner's"):
        resumed.members[0].learner.set_hyperparameters(other)


def test_fitness_is_the_drills_info_fitness_not_the_shaped_return(tmp_path) -> None:
    population, _ = _population(tmp_path)
    trainer, env = population.members[0], population.env
    fitness = episode_fitness(trainer, env, 2, seed=5)
    totals, shaped = [], []
    for e in range(2):  # The same deterministic rollouts, summed by hand.
        obs, _ = env.reset(seed=5 + e)
        state, done, total, weighted = trainer.actor.initial_state(1), False, 0.0, 0.0
        while not done:
            out = trainer.actor.act({k: v[None] for k, v in obs.items()}, state,
                                    deterministic=True)
            state = out.state
            obs, _, term, trunc, info = env.step(out.env_action[0])
            total += info["reward_ball_close_to_target"]
            weighted += sum(c.alpha * info[f"reward_{c.name}"] for c in trainer.config.channels)
            done = term or trunc
        totals.append(total)
        shaped.append(weighted)
    assert fitness == pytest.approx(np.mean(totals))
    assert fitness != pytest.approx(np.mean(shaped))


def test_old_population_json_loads_with_env_channels_or_fails_in_one_line(tmp_path) -> None:
    old = {"round": 1, "hypers": [{"policy_lr": 3e-4, "critic_lr": 2e-4}] * 2,
           "fitness": [[1.0], [2.0]], "events": [],
           "rng": np.random.default_rng(0).bit_generator.state}
    folder = tmp_path / "follow"
    folder.mkdir()
    (folder / "population.json").write_text(json.dumps(old))
    args = ["--workdir", str(tmp_path), "--tiny", "--walker", "boxhead", "--drills", "follow",
            "--no-progress"]
    with pytest.raises(SystemExit) as error:
        main(args)
    message = str(error.value)
    assert "\n" not in message and str(folder / "population.json") in message
    assert "--channels env" in message
    summary = main([*args, "--channels", "env"])  # the old theta^h: resumes at round 2
    population = json.loads((folder / "population.json").read_text())
    assert population["round"] == 2 and population["fitness"][0][0] == 1.0
    assert all(sorted(h) == ["critic_lr", "policy_lr"] for h in population["hypers"])
    # Round 2 only (no member checkpoints here: each trains from scratch to round 2's steps).
    assert summary["drills"][0]["env_steps"] == 2 * 2 * 40
    assert summary["drills"][0]["channels"] == [{"name": ENV_REWARD, "alpha": 1.0, "gamma": 0.99}]
    config = json.loads((tmp_path / "stage2.json").read_text())["config"]
    assert config["channels"] == "env"

