"""Crafted Stage 3 workdirs: paths out of the workdir (relative, absolute, through a link),
truncated / malformed / oversized state and config files. Each resume fails with a one-line
error naming the file, within ``CAP_MB``, and touches no file inside or outside the workdir."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest

from tests.security.capped import all_one_line_errors, run_capped, tree

torch = pytest.importorskip("torch")

SETUP = """
import torch
from baselines.stage3.config import tiny
from baselines.stage3.train import Stage3Run
torch.set_num_threads(1)
"""
RESUME = "Stage3Run(tiny(population=2), {workdir!r}, resume=True, show_progress=False)"


def _base_state(population: int = 2) -> dict:
    from baselines.league.elo import EloTable
    from baselines.league.payoff import PayoffTable

    return {
        "counters": {"env_steps": 10, "matches": 1, "rounds": 1, "checkpoints": 1},
        "thetas": [{} for _ in range(population)],
        "payoff": PayoffTable(population, 0.99).state_dict(),
        "elo": EloTable(16.0, anchors=["random"]).state_dict(),
        "pool": {"random": "random"},
        "rng": np.random.default_rng(0).bit_generator.state,
        "torch_rng": torch.get_rng_state().tolist(),
        "agent_files": [f"agent_{k}.1.pt" for k in range(population)],
        "past": [],
        "logs": {"elo": [], "fitness": [], "evolution": [], "metrics": []},
    }


def _cases(victim):
    """name -> (change to league.json or config.json, the file named, the problem)."""
    def league(**changes):
        return lambda state, config: (state.update(changes), None)[1]

    def drop(key):
        return lambda state, config: (state.pop(key), None)[1]

    def raw(text, file="league.json"):
        return lambda state, config: (file, text)

    return {
        "agent file relative": (league(agent_files=["../../victim/x.pt", "agent_1.1.pt"]),
                                "league.json", "agent_files[0] '../../victim/x.pt' is not "
                                               "agent_0.<n>.pt"),
        "agent file absolute": (league(agent_files=[str(victim / "x.pt"), "agent_1.1.pt"]),
                                "league.json", "is not agent_0.<n>.pt"),
        "agent file of another agent": (league(agent_files=["agent_1.1.pt", "agent_1.1.pt"]),
                                        "league.json", "agent_files[0] 'agent_1.1.pt'"),
        "past relative": (league(past=["../victim/x.safetensors"]), "league.json",
                          "past entry '../victim/x.safetensors' is not past/past_<k>"),
        "past absolute": (league(past=[str(victim / "x.safetensors")]), "league.json",
                          "past entry"),
        "pool relative": (league(pool={"s": "evaluators/../../victim/x.safetensors"}),
                          "league.json", "pool entry 'evaluators/../../victim/x.safetensors' "
                                         "leads outside"),
        "pool absolute": (league(pool={"s": str(victim / "x.safetensors")}), "league.json",
                          "is absolute"),
        "too many agent files": (league(agent_files=["agent_0.1.pt", "agent_1.1.pt",
                                                     "agent_2.1.pt"]),
                                 "league.json", "3 agent files for a population of 2"),
        "missing key": (drop("thetas"), "league.json", "key 'thetas' is missing"),
        "payoff of another size": (league(payoff={"decay": 0.99, "prior": 1.0, "matches": 0,
                                                  "wins": [[0.0] * 3] * 3,
                                                  "losses": [[0.0] * 3] * 3}),
                                   "league.json", "payoff wins and losses must be finite "
                                                  "(2, 2) tables"),
        "bad torch_rng": (league(torch_rng=[1, 2, 3]), "league.json",
                          f"torch_rng must be {len(torch.get_rng_state())} bytes"),
        "torch_rng out of range": (league(torch_rng=[300] * len(torch.get_rng_state())),
                                   "league.json", "integers in [0, 255]"),
        "bad numpy rng": (league(rng={"bit_generator": "nope"}), "league.json",
                          "not a valid Stage 3 state"),
        "counters not numbers": (league(counters={"env_steps": "many"}), "league.json",
                                 "counters must be numbers"),
        "truncated league": (raw('{"counters": {"env_steps": 1'), "league.json",
                             "not a readable Stage 3 state (JSONDecodeError"),
        "league not an object": (raw("[1, 2]"), "league.json", "expected a JSON object, got list"),
        "deep league": (raw("[" * 200_000 + "]" * 200_000), "league.json",
                        "nested too deeply"),
        "config not JSON": (raw("population: 4", "config.json"), "config.json",
                            "not a readable Stage 3 config"),
        "config population 1e6": (raw(None, "config.json:population=1000000"), "config.json",
                                  "population must be an integer in [2, 256], got 1000000"),
        "config population float": (raw(None, "config.json:population=1e6"), "config.json",
                                    "got 1000000.0"),
        "config unknown key": (raw(None, "config.json:lstm_units=5"), "config.json",
                               "unexpected keyword argument 'lstm_units'"),
        "config a list": (raw("[]", "config.json"), "config.json",
                          "expected a JSON object, got list"),
    }


def test_crafted_stage3_workdirs(tmp_path):
    from baselines.stage3.config import tiny

    victim = tmp_path / "victim"
    victim.mkdir()
    for name in ("x.pt", "x.safetensors", "x.json"):
        (victim / name).write_bytes(b"precious")
    config = tiny(population=2).to_dict()
    cases, expected = {}, {}
    for name, (change, file, problem) in _cases(victim).items():
        workdir = tmp_path / name.replace(" ", "_")
        (workdir / "agents").mkdir(parents=True)
        state, cfg = _base_state(), dict(config)
        override = change(state, cfg)
        (workdir / "league.json").write_text(json.dumps(state))
        (workdir / "config.json").write_text(json.dumps(cfg))
        if override is not None:
            target, text = override
            if ":" in target:  # config.json:key=value, a JSON value
                key, value = target.split(":")[1].split("=")
                cfg[key] = json.loads(value)
                (workdir / "config.json").write_text(json.dumps(cfg))
            else:
                (workdir / target).write_text(text)
        for k in range(2):
            (workdir / "agents" / f"agent_{k}.1.pt").write_bytes(b"agent")
        cases[name] = RESUME.format(workdir=str(workdir))
        expected[name] = (workdir / file, problem)
    link = tmp_path / "agent_file_through_a_link"
    shutil.copytree(tmp_path / "missing_key", link, symlinks=True)
    state = _base_state()
    (link / "league.json").write_text(json.dumps(state))
    (link / "agents" / "agent_0.1.pt").unlink()
    (link / "agents" / "agent_0.1.pt").symlink_to(victim / "x.pt")
    cases["agent file through a link"] = RESUME.format(workdir=str(link))
    expected["agent file through a link"] = (link / "league.json", "agent_files[0] "
                                             "'agent_0.1.pt' leads outside")
    before = tree(tmp_path)
    results = run_capped(cases, SETUP)
    all_one_line_errors(results, expected)
    assert tree(tmp_path) == before  # nothing written, moved or deleted, in or out
    assert all((victim / n).read_bytes() == b"precious" for n in ("x.pt", "x.safetensors"))


@pytest.mark.parametrize("agent_file", ["../../victim/x.pt", "/etc/passwd"])
def test_analysis_opens_only_agent_files_inside_the_run(tmp_path, agent_file):
    from baselines.analysis.loading import top_agent_file

    (tmp_path / "agents").mkdir()
    (tmp_path / "config.json").write_text("{}")
    (tmp_path / "league.json").write_text(json.dumps(
        {"agent_files": [agent_file], "elo": {"ratings": {agent_file.split(".")[0]: 1.0}}}))
    with pytest.raises(ValueError, match=f"agent file of {tmp_path / 'league.json'} "
                                         f"'{agent_file}' (leads outside|is absolute)"):
        top_agent_file(tmp_path)
