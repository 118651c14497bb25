"""A teacher prior: any registered policy distilled into a Gaussian prior for Stage 3.

    python -m baselines.stage3.teacher --teacher chaser_shooter --out runs/teacher/shooter
    python -m baselines.stage3 --walker boxhead --regularise-to runs/teacher/shooter ...

**Not in the paper.** The paper's football agents are regularised toward drill priors
distilled from RL drill experts (Sec. 3.3-3.4) and, in the second generation, toward the best
first-generation agent. For BoxHead on 2 CPUs, where only the follow drill has a trained
expert (docs/stage2.md) and random play scores no goal in the shoot drill, a scripted bot
(``football_env.bots``) or a shipped team can stand in for the expert: it plays football
matches (its actions sampled with Gaussian noise of ``std``, as Stage 2 samples its
experts, so the states cover its mistakes), and a Gaussian
policy on the football observation is fitted to N(teacher action, std) by the same KL as
Stage 2's distillation (``baselines.stage2.distill``). The file is an exported policy
(``baselines.policy``) that ``--regularise-to`` loads as one more prior. A teacher shapes the
agents, so it leaves the evaluator pool (``Stage3Config.shaping_policies``).
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from baselines.stage2.config import DistillConfig

if TYPE_CHECKING:
    from baselines.stage2.distill import DistillData
    from baselines.stage3.config import Stage3Config

ROLE = "teacher_prior"


def teacher_of(policy_file: str | Path | None) -> str | None:
    """The teacher a teacher-prior file was distilled from (None for other policy files)."""
    if not policy_file:
        return None
    from baselines.policy import policy_paths

    json_path = policy_paths(policy_file)[1]
    meta = json.loads(json_path.read_text()) if json_path.exists() else {}
    return str(meta["teacher"]) if meta.get("role") == ROLE else None


def collect_teacher(teacher: str, opponents: Sequence[str], config: Stage3Config,
                    matches: int, std: float, seed: int = 0, actor: str | None = None
                    ) -> DistillData:
    """The teacher's states and targets over ``matches`` training-length matches, sides
    alternating, opponents cycling through ``opponents``; the teacher acts with its action
    plus N(0, std^2) noise (clipped by the env), the target is N(its action, std^2).

    With ``actor`` (e.g. the prior distilled so far) that policy acts instead, noise added
    likewise, and the teacher only labels the states it visits: a DAgger round (Ross et al.
    2011), so the prior learns the teacher's answer where its own mistakes lead."""
    from baselines.league.evaluators import evaluator_team
    from baselines.league.match import team_players
    from baselines.stage2.distill import DistillData
    from baselines.stage3.train import make_env

    if not opponents:
        raise ValueError("collect_teacher needs at least one opponent (e.g. 'random')")
    if std <= 0:
        raise ValueError(f"teacher std must be positive, got {std!r}")
    env = make_env(config.to_dict())
    rng = np.random.default_rng(seed)
    keys = list(env.observation_space(env.possible_agents[0]).spaces)
    rows: dict[str, list[np.ndarray]] = {k: [] for k in keys}
    targets: list[np.ndarray] = []
    players = (team_players(env, 0), team_players(env, 1))
    for m in range(matches):
        side = m % 2
        ours = evaluator_team(teacher, env, seed + m)
        acting = evaluator_team(actor, env, seed + m) if actor else None
        theirs = evaluator_team(opponents[m % len(opponents)], env, seed + 100_000 + m)
        observations, _ = env.reset(seed=seed + m)
        for team, who in ((ours, side), (acting, side), (theirs, 1 - side)):
            if team is not None:
                team.reset(players[who])
        while env.agents:
            mine = {p: observations[p] for p in players[side]}
            labels = ours(mine)
            actions = acting(mine) if acting else dict(labels)
            for p, action in actions.items():
                for k in keys:
                    rows[k].append(np.asarray(observations[p][k], np.float32))
                targets.append(labels[p])
                actions[p] = (action + std * rng.standard_normal(action.shape)).astype(
                    np.float32)
            actions.update(theirs({p: observations[p] for p in players[1 - side]}))
            observations, *_ = env.step(actions)
    env.close()
    mean = np.stack(targets)
    return DistillData({k: np.stack(v) for k, v in rows.items()}, mean,
                       np.full_like(mean, std))


def distill_teacher(teacher: str, out: str | Path, config: Stage3Config,
                    opponents: Sequence[str] = ("random",), matches: int = 40,
                    std: float = 0.4, distill_config: DistillConfig | None = None,
                    seed: int = 0, command: str = "", dagger_rounds: int = 0) -> dict:
    """Collects the teacher's states, distils the prior and exports it to ``out``, then
    ``dagger_rounds`` times adds ``matches`` more with the prior acting (teacher-labelled)
    and distils again on all states; returns the file's metadata."""
    from baselines.policy import export_policy, policy_paths
    from baselines.stage2.distill import DistillData, distill
    from baselines.stage3.train import make_env

    dcfg = distill_config or DistillConfig()
    env = make_env(config.to_dict())
    agent = env.possible_agents[0]
    space, action_space = env.observation_space(agent), env.action_space(agent)
    env.close()
    data = collect_teacher(teacher, opponents, config, matches, std, seed)
    metadata: dict = {}
    for round_ in range(dagger_rounds + 1):
        if round_:
            more = collect_teacher(teacher, opponents, config, matches, std,
                                   seed + 1_000_000 * round_, actor=str(policy_paths(out)[0]))
            data = DistillData({k: np.concatenate([v, more.observations[k]])
                                for k, v in data.observations.items()},
                               np.concatenate([data.mean, more.mean]),
                               np.concatenate([data.std, more.std]))
        prior, loss, losses = distill(data, space, True, dcfg)
        metadata = {"role": ROLE, "teacher": teacher, "opponents": list(opponents),
                    "matches": matches, "dagger_rounds": round_,
                    "match_seconds": config.train_time_limit, "teacher_std": std,
                    "distillation_loss": loss, "distillation_losses": losses,
                    "distillation_states": len(data), "team_size": config.team_size,
                    "command": command}
        export_policy(out, prior, action_space, walker=config.walker, metadata=metadata)
    return metadata


def main(argv: Sequence[str] | None = None) -> dict:
    from baselines.stage3.config import PRESETS

    p = argparse.ArgumentParser(prog="python -m baselines.stage3.teacher",
                                description=__doc__.split("\n\n")[0])
    p.add_argument("--teacher", required=True,
                   help="registered policy to distil (a bot, a shipped team, a policy file)")
    p.add_argument("--out", required=True, help="output NAME (.safetensors + .json)")
    p.add_argument("--opponents", nargs="+", default=["random"],
                   help="opponents of the teacher's matches (keep held-out evaluators out)")
    p.add_argument("--preset", choices=sorted(PRESETS), default="boxhead")
    p.add_argument("--matches", type=int, default=40)
    p.add_argument("--std", type=float, default=0.4, help="teacher's action noise and "
                                                         "target stddev")
    p.add_argument("--distill-steps", type=int, default=DistillConfig.steps)
    p.add_argument("--seeds", type=int, nargs="+", default=list(DistillConfig.seeds))
    p.add_argument("--dagger-rounds", type=int, default=0,
                   help="rounds of states visited by the prior itself, labelled by the teacher")
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args(argv)
    config = PRESETS[args.preset]()
    dcfg = replace(DistillConfig(), steps=args.distill_steps, seeds=tuple(args.seeds))
    try:
        meta = distill_teacher(args.teacher, args.out, config, args.opponents, args.matches,
                               args.std, dcfg, args.seed, dagger_rounds=args.dagger_rounds,
                               command="python -m baselines.stage3.teacher " +
                               " ".join(sys.argv[1:] if argv is None else argv))
    except (ValueError, KeyError) as error:
        raise SystemExit(f"teacher: {error}") from error
    print(json.dumps({k: meta[k] for k in ("teacher", "distillation_loss",
                                           "distillation_states")}))
    return meta


if __name__ == "__main__":
    main()
