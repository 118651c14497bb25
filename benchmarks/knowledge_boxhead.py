"""What a BoxHead Stage 3 agent knows (issue 15): cpd, probe, knowledge and prior-kl on a run.

Runs the four ``baselines.analysis`` commands (``docs/knowledge.md``) on the top agent by Elo
of a Stage 3 workdir, loaded with its critic (``--agent RUN_DIR``), into one report folder,
with settings that finish in about ten minutes on one core (``--quick``: about a minute, for
smoke runs), then prints the headline numbers of each analysis, each beside the reference
the analysis itself measures (the players' CPD for the ball's, LR on raw observations for LR
on the internal state, 0.5 for a neutral probe score), and where its files are:

* ``cpd``: CPD of the ball and of each other player, and the ball's ratio to them;
* ``probe``: probe score, pass-value correlation of passer and receiver (the 2v2 probe with a
  1v1 agent cloned into the home team; see ``probe.md``);
* ``knowledge``: balanced accuracy of LR on raw observations, LR and MLP on the internal
  state (a feed-forward agent's torso output), averaged over the features probed, and the
  most selective unit;
* ``prior-kl``: kicks, KL to the priors (``--prior``; none by default) and the mean
  ``alpha_l * Q_l`` of each value channel.

    python benchmarks/knowledge_boxhead.py --run runs/league_boxhead \
        --out runs/league_boxhead/knowledge

Writes ``OUT/{cpd,probe,knowledge,prior_kl}.md|json``, their PNGs and
``OUT/knowledge_boxhead.json`` (the summary printed, with CPU seconds per command).
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path
from typing import Any

import numpy as np

#: Per command: the settings of a full run (about ten minutes on one core) and of --quick.
SETTINGS: dict[str, dict[str, list[str]]] = {
    "cpd": {"full": ["--states", "16", "--replacements", "4"],
            "quick": ["--states", "3", "--replacements", "2"]},
    "probe": {"full": ["--episodes", "16", "--kickoffs", "8", "--velocities", "8",
                       "--grid", "16"],
              "quick": ["--episodes", "2", "--kickoffs", "2", "--velocities", "4",
                        "--grid", "4"]},
    "knowledge": {"full": ["--games", "4", "--time-limit", "20", "--horizons", "10", "30",
                           "100", "--max-samples", "1500", "--tsne-samples", "1000"],
                  "quick": ["--games", "2", "--time-limit", "5", "--horizons", "10",
                            "--no-mlp", "--max-samples", "400", "--tsne-samples", "150"]},
    "prior-kl": {"full": ["--games", "4", "--time-limit", "20"],
                 "quick": ["--games", "1", "--time-limit", "4"]},
}


SUMMARY = "knowledge_boxhead.json"


def _mean(values: list[float]) -> float:
    return float(np.mean(values)) if values else float("nan")


def headline(command: str, data: dict[str, Any]) -> dict[str, Any]:
    """The numbers of one analysis's JSON worth printing."""
    if command == "cpd":
        s = data["summary"]
        ball = s["ball"]["mean"]
        return {"ball": ball, **{f"{k}": v["mean"] for k, v in s.items()
                                 if k.startswith("all_")},
                **{f"ball/{k}": ball / v["mean"] if v["mean"] > 0 else float("inf")
                   for k, v in s.items() if k.startswith("all_")}}
    if command == "probe":
        out = {"probe_score": data["probe_score"]["mean"],
               "probe_score_se": data["probe_score"]["se"]}
        pvc = data.get("pass_value_correlation")
        out |= ({f"pvc_{role}": v["pvc"] for role, v in pvc.items()} if pvc
                else {"pvc": "skipped (no values)"})
        return out
    if command == "knowledge":
        rows = [r for r in data["probes"].values() if "lr_core" in r]
        best = max(data["selectivity"].items(), key=lambda kv: kv[1]["accuracy"],
                   default=(None, None))
        return {"features_probed": len(rows), "states": data["states"],
                "internal_state": data.get("internal_state"),
                "lr_raw": _mean([r["lr_raw"]["mean"] for r in rows]),
                "lr_core": _mean([r["lr_core"]["mean"] for r in rows]),
                "mlp_core": _mean([r["mlp_core"]["mean"] for r in rows if "mlp_core" in r]),
                "most_selective": None if best[0] is None else
                f"{best[0]}: unit {best[1]['unit']}, {best[1]['accuracy']:.3f}"}
    return {"kicks": data["kicks"],
            "priors": {k: v["mean"] for k, v in data["priors"].items()} or "none given",
            "mean_alpha_q": data["value_means"] or "no values"}


def _fmt(value: Any) -> str:
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k} {_fmt(v)}" for k, v in value.items()) + "}"
    if isinstance(value, float):
        return "n/a" if np.isnan(value) else f"{value:.4g}"
    return str(value)


def main(argv: list[str] | None = None) -> dict[str, Any]:
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--run", required=True, type=Path, help="Stage 3 workdir")
    p.add_argument("--out", required=True, type=Path, help="report folder")
    p.add_argument("--agent", default=None,
                   help="agent spec instead of the run's top agent (e.g. "
                        "RUN/policies/agent_1.json)")
    p.add_argument("--prior", action="append", default=[], help="NAME=AGENT for prior-kl")
    p.add_argument("--quick", action="store_true", help="smoke settings (about a minute)")
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args(argv)

    os.environ.setdefault("HUMANOID_FOOTBALL_PROGRESS", "0")
    from baselines.analysis import cli
    from baselines.analysis.loading import agent_info

    agent = args.agent or str(args.run)
    info = agent_info(agent)
    print(f"agent: {info.label} ({info.walker}, trained {info.team_size}v{info.team_size})")
    scale = "quick" if args.quick else "full"
    summary: dict[str, Any] = {"agent": info.label, "run": str(args.run), "scale": scale}
    for command, settings in SETTINGS.items():
        extra = [f"--prior={x}" for x in args.prior] if command == "prior-kl" else []
        t0, c0 = time.monotonic(), time.process_time()
        cli.main([command, "--agent", agent, "--out", str(args.out), "--seed",
                  str(args.seed), *settings[scale], *extra])
        name = command.replace("-", "_")
        data = json.loads((args.out / f"{name}.json").read_text())
        summary[command] = {**headline(command, data),
                            "cpu_s": round(time.process_time() - c0, 1),
                            "wall_s": round(time.monotonic() - t0, 1),
                            "files": sorted(f.name for f in args.out.glob(f"{name}*")
                                            if f.name != SUMMARY)}
    print(f"\n## Knowledge of {info.label} ({scale} settings)\n")
    for command in SETTINGS:
        row = summary[command]
        numbers = ", ".join(f"{k} {_fmt(v)}" for k, v in row.items()
                            if k not in ("files", "cpu_s", "wall_s"))
        print(f"* {command} ({row['cpu_s']} s CPU): {numbers}")
        print(f"  files: {', '.join(str(args.out / f) for f in row['files'])}")
    path = args.out / SUMMARY
    from baselines.common.files import jsonable, write_json

    write_json(path, jsonable(summary, nonfinite_as_null=True), indent=2)
    print(f"\nsummary: {path}")
    return summary


if __name__ == "__main__":
    main()
