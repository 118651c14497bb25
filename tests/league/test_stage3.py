"""Stage 3 end to end at toy scale: the loop, its files, resume after a kill, generations."""

from __future__ import annotations

import csv
import json

import pytest
import torch

from baselines.stage3.config import ABLATIONS, tiny
from baselines.stage3.train import Stage3Run, load_drill_priors


def _config(**kw):
    base = dict(population=2, train_time_limit=0.45, eval_time_limit=0.3, eval_matches=2,
                max_env_steps=150, minutes=30.0, eval_every_steps=60, eligible_steps=50)
    base.update(kw)
    return tiny(**base)


@pytest.fixture(scope="module")
def finished_run(tmp_path_factory):
    torch.set_num_threads(1)
    workdir = tmp_path_factory.mktemp("s3")
    run = Stage3Run(_config(matches_per_worker=2), workdir, show_progress=False)
    summary = run.run()
    run.close()
    return workdir, summary


def _rows(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def test_a_tiny_run_leaves_every_table_and_plot(finished_run):
    workdir, summary = finished_run
    for name in ("config.json", "league.json", "summary.json", "elo.csv", "fitness.csv",
                 "payoff.csv", "evolution.csv", "metrics.csv", "elo.png", "payoff.png"):
        assert (workdir / name).exists(), name
    assert summary["env_steps"] >= 150 and len(summary["top3"]) == 2
    assert (workdir / "best_agent.json").exists()
    elo = _rows(workdir / "elo.csv")
    assert {r["player"] for r in elo} >= {"agent_0", "agent_1", "random", "chaser"}
    assert {r["kind"] for r in elo} == {"agent", "evaluator"}
    for event in _rows(workdir / "evolution.csv"):  # events only where fitness differed
        assert float(event["child_fitness"]) <= float(event["parent_fitness"])
    assert (workdir / "evaluators" / "snapshot_0.safetensors").exists()
    state = json.loads((workdir / "league.json").read_text())
    snapshots = [n for n in state["pool"] if n.startswith("snapshot_")]
    assert 1 <= len(snapshots) <= 2  # tiny keeps the 2 newest frozen agents
    assert sorted(p.name for p in (workdir / "agents").iterdir()) == sorted(state["agent_files"])
    metrics = _rows(workdir / "metrics.csv")
    assert "return/scoring" in metrics[0] and float(metrics[-1]["steps_per_s"]) > 0
    assert [int(r["matches"]) for r in metrics][:2] == [2, 4]  # two matches per round


def test_an_existing_run_is_never_overwritten_without_resume(finished_run):
    workdir, _ = finished_run
    with pytest.raises(FileExistsError, match="--resume"):
        Stage3Run(_config(), workdir, show_progress=False)


def test_a_killed_run_resumes_from_its_last_checkpoint(tmp_path):
    torch.set_num_threads(1)
    run = Stage3Run(_config(max_env_steps=250), tmp_path, show_progress=False)

    def kill(r):
        if r.counters["rounds"] == 3:
            raise KeyboardInterrupt  # the process dies mid-run

    run.on_round = kill
    with pytest.raises(KeyboardInterrupt):
        run.run()
    saved = json.loads((tmp_path / "league.json").read_text())
    (tmp_path / "agents" / ".agent_0.9.pt.partial-x.pt").write_bytes(b"half")  # torn write
    resumed = Stage3Run(_config(max_env_steps=250), tmp_path, resume=True, show_progress=False)
    assert not list((tmp_path / "agents").glob(".*partial*"))
    assert resumed.counters["matches"] == saved["counters"]["matches"] == 3
    assert resumed.payoff.matches == 3
    steps = resumed._call(0, "state_dict", False)["counters"]["env_steps"]
    assert steps == run.agents[0].env_steps  # replay bookkeeping restored
    assert len(resumed.agents[0].replay) == len(run.agents[0].replay)
    summary = resumed.run()
    resumed.close()
    assert summary["env_steps"] >= 250
    matches = [int(r["matches"]) for r in _rows(tmp_path / "metrics.csv")]
    assert matches == list(range(1, len(matches) + 1))  # no gap, no duplicate


def test_past_opponents_train_only_the_home_side_and_come_back_on_resume(tmp_path):
    """With ``past_opponents=1`` every training match after the first Elo round is against a
    frozen earlier agent: no payoff is recorded, only the home agent gets experience, and a
    resumed run has the same past opponents."""
    torch.set_num_threads(1)
    cfg = _config(past_opponents=1.0, max_env_steps=100, matches_per_worker=2)
    run = Stage3Run(cfg, tmp_path, show_progress=False)
    run.run()
    rounds = run.counters["evaluations"]  # the top agent frozen at every Elo round
    assert rounds >= 2 and run.past == [f"past/past_{k}.safetensors" for k in range(rounds)]
    assert (tmp_path / "past" / "past_0.json").exists()
    assert run.payoff.matches == 0  # past opponents stay out of the payoff matrix
    played = run.counters["env_steps"]
    learnt = sum(a.env_steps for a in run.agents)
    assert learnt == played // 2 > 0  # the away (past) side's steps trained nobody
    pairs = run._pairs(64)
    assert all(i < cfg.population <= j < cfg.population + len(run.past) for i, j in pairs)
    weights = run._past_specs[1]["weights"]
    run.close()
    resumed = Stage3Run(cfg, tmp_path, resume=True, show_progress=False)
    assert resumed.past == run.past
    for key, value in resumed._past_specs[1]["weights"].items():
        assert torch.equal(value, weights[key]), key
    resumed.close()
    with pytest.raises(ValueError, match="past_opponents"):
        tiny(past_opponents=1.5)


def test_second_generation_regularises_toward_a_first_generation_snapshot(finished_run,
                                                                          tmp_path):
    workdir, _ = finished_run
    snap = str(workdir / "evaluators" / "snapshot_0.safetensors")
    cfg = _config(regularise_to=snap, generation=2, max_env_steps=100, eval_every_steps=10**6)
    assert "lambda" in {s.name for s in cfg.pbt().specs} and cfg.num_priors() == 1
    run = Stage3Run(cfg, tmp_path, show_progress=False)
    assert len(run.agents[0].learner.priors) == 1
    run.run()
    run.close()
    assert any(r.get("prior_kl") for r in _rows(tmp_path / "metrics.csv"))


def test_the_least_fit_agent_inherits_and_an_all_draw_league_does_not_evolve(tmp_path):
    torch.set_num_threads(1)
    run = Stage3Run(_config(population=3), tmp_path / "run", show_progress=False)
    try:
        for _ in range(3):
            run.payoff.record(0, 1, 0)  # draws: every agent equally fit
        run.evolve()
        assert run.logs["evolution"] == []
        run.payoff.record(2, 1, 1)  # agent_2 beats agent_1: agent_1 is the least fit
        run.evolve()
        [event] = run.logs["evolution"]
        assert event["child"] == "agent_1" and event["parent"] in ("agent_0", "agent_2")
        parent = run.names.index(event["parent"])
        child_weights = run._call(1, "policy_spec")["weights"]
        for key, value in run._call(parent, "policy_spec")["weights"].items():
            assert torch.equal(child_weights[key], value), key
    finally:
        run.close()


def test_ablations_choose_channels_and_priors():
    assert [c.name for c in tiny(ablation="sparse").channels] == ["scoring", "conceding"]
    assert "territory" in [c.name for c in tiny(ablation="coordination").channels]
    assert tiny(priors=("a.safetensors",)).use_priors
    assert tiny(regularise_to="gen1.json").num_priors() == 1
    # no_priors is lambda = 0: no prior-KL term at all, so priors or a teacher contradict it.
    no_priors = tiny(ablation="no_priors")
    assert not no_priors.use_priors and no_priors.num_priors() == 0
    assert "lambda" not in {s.name for s in no_priors.pbt().specs}
    for given in ({"priors": ("a.safetensors",)}, {"regularise_to": "gen1.json"}):
        with pytest.raises(ValueError, match="lambda = 0"):
            tiny(ablation="no_priors", **given)
    assert set(ABLATIONS) == {"full", "sparse", "no_priors", "coordination"}
    names = {s.name for s in tiny().pbt().specs}
    assert "lambda" not in names and "alpha/closest_velocity_to_ball" in names
    with pytest.raises(ValueError, match="unknown ablation"):
        tiny(ablation="nope")


def test_channel_settings_and_learning_rates_set_where_pbt_starts():
    from baselines.stage3.config import boxhead

    cfg = boxhead()
    channels = {c.name: c for c in cfg.channels}
    assert channels["velocity_ball_to_goal"].gamma == 0.99
    assert channels["closest_velocity_to_ball"].alpha == 0.3
    specs = {s.name: s for s in cfg.pbt().specs}
    assert (specs["alpha/scoring"].init_low, specs["alpha/scoring"].init_high) == (1.5, 6.0)
    assert specs["gamma/velocity_ball_to_goal"].init_low == pytest.approx(0.98)
    assert (specs["policy_lr"].init_low, specs["policy_lr"].init_high) == (5e-4, 2e-3)
    # --tiny shrinks the preset, keeping its channels; the paper preset has football's.
    assert tiny().channels[2].alpha == 0.3 and tiny("paper").channels[2].alpha == 0.01
    assert [c.name for c in boxhead(ablation="sparse").channels] == ["scoring", "conceding"]
    with pytest.raises(ValueError, match="territory"):
        tiny(channel_settings={"territory": {"alpha": 1.0}})  # not in the 'full' ablation
    with pytest.raises(ValueError, match="positive"):
        tiny(channel_settings={"scoring": {"alpha": 0.0}})
    with pytest.raises(ValueError, match="may set"):
        tiny(channel_settings={"scoring": {"beta": 1.0}})


def test_drill_priors_hook_fails_fast_without_stage2():
    pytest.importorskip("torch")
    try:
        import baselines.stage2  # noqa: F401
    except ImportError:
        with pytest.raises(SystemExit, match="baselines.stage2"):
            load_drill_priors(["follow.safetensors"])
    else:
        pytest.skip("baselines.stage2 is present")


def test_cli_flags_override_the_preset():
    from baselines.stage3.cli import build_parser, config_from_args

    args = build_parser().parse_args(["--workdir", "x", "--tiny", "--population", "5",
                                      "--eval-seconds", "2", "--ablation", "sparse",
                                      "--matches-per-worker", "3"])
    cfg = config_from_args(args)
    assert (cfg.population, cfg.eval_time_limit, cfg.ablation) == (5, 2.0, "sparse")
    assert cfg.matches_per_worker == 3
    with pytest.raises(ValueError, match=r"matches_per_worker must be an integer in \[1, 1024\]"):
        tiny(matches_per_worker=0)
    assert cfg.train_time_limit == tiny().train_time_limit
    args = build_parser().parse_args(["--workdir", "x", "--channel-settings",
                                      '{"velocity_ball_to_goal": {"alpha": 2.0, "gamma": 0.9}}'])
    channels = {c.name: c for c in config_from_args(args).channels}
    assert (channels["velocity_ball_to_goal"].alpha,
            channels["velocity_ball_to_goal"].gamma) == (2.0, 0.9)
    assert channels["scoring"].alpha == 1.0  # the preset's settings are replaced, not merged
    with pytest.raises(ValueError, match="does not use"):
        config_from_args(build_parser().parse_args(
            ["--workdir", "x", "--channel-settings", '{"territory": {"alpha": 1.0}}']))


def test_bot_opponents_train_the_home_side_and_leave_the_evaluator_pool(tmp_path):
    """With ``bot_opponents=1`` every training match is against a training bot: no payoff
    is recorded, only the home agent learns, the metrics log the results against the bots,
    and the bots are not in the held-out evaluator pool."""
    torch.set_num_threads(1)
    cfg = _config(bot_opponents=1.0, training_bots=("chaser", "defender"), max_env_steps=60,
                  matches_per_worker=2)
    run = Stage3Run(cfg, tmp_path, show_progress=False)
    assert "random" in run.pool and not {"chaser", "defender"} & set(run.pool)
    run.run()
    run.close()
    assert run.payoff.matches == 0
    assert sum(a.env_steps for a in run.agents) == run.counters["env_steps"] // 2 > 0
    first_bot = run._bot_index(0)
    pairs = run._pairs(64)
    assert all(i < cfg.population and j in (first_bot, first_bot + 1) for i, j in pairs)
    assert {j for _, j in pairs} == {first_bot, first_bot + 1}  # both bots drawn
    metrics = _rows(tmp_path / "metrics.csv")
    assert all(int(r["bot_matches"]) == 2 and -1 <= float(r["result_vs_bots"]) <= 1
               for r in metrics)
    assert {r["player"] for r in _rows(tmp_path / "elo.csv")}.isdisjoint({"chaser", "defender"})


def test_bot_opponents_are_checked():
    with pytest.raises(ValueError, match="needs training_bots"):
        tiny(bot_opponents=0.5)
    with pytest.raises(ValueError, match="bot_opponents is a share"):
        tiny(bot_opponents=2.0, training_bots=("chaser",))
    with pytest.raises(ValueError, match="not built-in evaluators"):
        tiny(bot_opponents=0.5, training_bots=("goalie",))
    with pytest.raises(ValueError, match="held out"):
        tiny(bot_opponents=0.5, training_bots=("chaser",), evaluators=("random", "chaser"))


def test_each_invocation_is_recorded_in_the_workdir(tmp_path):
    from baselines.stage3.cli import record_command, recorded_commands

    with pytest.raises(FileNotFoundError, match="commands.txt"):
        recorded_commands(tmp_path)
    record_command(tmp_path, ["--workdir", str(tmp_path), "--channel-settings",
                              '{"scoring": {"alpha": 3}}'])
    record_command(tmp_path, ["--workdir", str(tmp_path), "--resume"])
    first, resumed = recorded_commands(tmp_path)
    assert first.startswith("python -m baselines.stage3 --workdir")
    assert "'{\"scoring\": {\"alpha\": 3}}'" in first  # quoted: the line runs as written
    assert resumed.endswith("--resume")
