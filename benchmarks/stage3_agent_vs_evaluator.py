"""One Stage 3 BoxHead agent trained against a fixed evaluator: a quick probe of settings.

Used to choose the ``boxhead`` preset's starting channel weights and discounts
(``baselines.stage3.config.boxhead``, ``docs/league.md``): a single ``LeagueAgent`` (no
population, no self-play) learns for ``--minutes`` against ``--opponent``, printing the mean
per-channel returns of the last 4 training matches (15 s, ``--train-seconds``), then plays
``--eval-matches`` deterministic 90 s matches against each of ``--eval-opponents`` (sides
alternate) with the league's own evaluation (``MatchWorker.eval_match``). Every 4 matches it
also prints the share of steps whose policy mean lies outside the action box, per dimension
and the spread of the means over states (``baselines.policy.diagnostics``; docs/league.md,
eighth run).

    python benchmarks/stage3_agent_vs_evaluator.py --minutes 25 \\
        --theta '{"alpha/closest_velocity_to_ball": 0.3, "alpha/velocity_ball_to_goal": 1.0,
                  "gamma/velocity_ball_to_goal": 0.99, "gamma/closest_velocity_to_ball": 0.9,
                  "alpha/scoring": 3.0, "policy_lr": 1e-3, "critic_lr": 1e-3}' \\
        --mpo '{"epsilon_mean": 0.05}'
"""

from __future__ import annotations

import argparse
import dataclasses
import functools
import json
import tempfile
import time

import numpy as np
import torch

from baselines.league.agent import LeagueAgent
from baselines.league.evaluators import evaluator_team
from baselines.league.match import play_match
from baselines.league.pbt import sample_hyperparameters
from baselines.league.worker import MatchWorker
from baselines.policy import export_policy, load_policy
from baselines.policy.diagnostics import mean_statistics
from baselines.stage3.config import boxhead
from baselines.stage3.train import make_env, mpo_config
from football_env.constants import EVALUATION_TIME_LIMIT


def agent_means(agent: LeagueAgent, env) -> dict[str, list[float]]:
    """:func:`baselines.policy.diagnostics.mean_statistics` of ``agent``'s exported policy."""
    with tempfile.TemporaryDirectory() as tmp:
        export_policy(f"{tmp}/probe", agent.actor, env.action_space("home_0"),
                      walker="boxhead")
        return mean_statistics(load_policy(f"{tmp}/probe"), env)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--minutes", type=float, default=25.0)
    p.add_argument("--opponent", default="random", help="evaluator trained against")
    p.add_argument("--theta", default="{}", help="JSON: theta^h entries to fix")
    p.add_argument("--mpo", default="{}", help="JSON: MPO settings over the boxhead preset")
    p.add_argument("--train-seconds", type=float, default=None,
                   help="training match length (None: the boxhead preset's 15 s)")
    p.add_argument("--eval-matches", type=int, default=12)
    p.add_argument("--eval-opponents", nargs="+", default=["random", "chaser"])
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args()
    torch.set_num_threads(1)
    cfg = boxhead(mpo={**boxhead().mpo, **json.loads(args.mpo)}, seed=args.seed,
                  **({} if args.train_seconds is None else
                     {"train_time_limit": args.train_seconds}))
    env = make_env(cfg.to_dict())
    mpo = mpo_config(cfg, env.observation_space("home_0"))
    theta = sample_hyperparameters(cfg.pbt(), np.random.default_rng(args.seed))
    theta.update(json.loads(args.theta))
    agent = LeagueAgent("probe", env.observation_space("home_0"), env.action_space("home_0"),
                        mpo, theta, [], args.seed)
    start, returns, m = time.monotonic(), [], 0
    while time.monotonic() - start < args.minutes * 60:
        team = agent.team(record=True)
        out = play_match(env, team, evaluator_team(args.opponent, env, seed=m), seed=m,
                         observers=[team.observe])
        agent.env_steps += team.steps
        agent.learn()
        returns.append(team.channel_returns.mean(0))
        m += 1
        if m % 4 == 0:
            print(f"{time.monotonic() - start:6.0f} s  {agent.env_steps} env steps  returns "
                  f"{np.round(np.mean(returns[-4:], axis=0), 2).tolist()}  score {out.score}"
                  f"  means {agent_means(agent, env)}", flush=True)
    # Evaluation as the league's Elo rounds play it (MatchWorker.eval_match), in 90 s matches.
    worker = MatchWorker(functools.partial(make_env, dataclasses.replace(
        cfg, eval_time_limit=EVALUATION_TIME_LIMIT).to_dict()), args.seed)
    spec = agent.policy_spec()
    for opponent in args.eval_opponents:
        d = np.asarray([worker.eval_match(spec, opponent, k % 2 == 0, 777 + k)[1]
                        for k in range(args.eval_matches)], float)
        se = d.std(ddof=1) / np.sqrt(len(d))
        print(f"vs {opponent}: goal difference {d.mean():.2f} +- {se:.2f} (s.e.) over "
              f"{len(d)} matches of {EVALUATION_TIME_LIMIT:.0f} s; {json.dumps(theta)}",
              flush=True)


if __name__ == "__main__":
    main()
