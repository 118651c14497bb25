"""The Stage 3 orchestrator: a football population trained by self-play and PBT.

Paper Algorithm 1 with the football choices of Sec. 3.4 and the appendix "Multi-Agent
Population Fitness Measure", evaluated as in Sec. 4.2. One *round*:

1. Matchmaking: ``matches_per_worker`` pairs ``(i, j)`` per match worker, uniform with
   replacement; each agent is cloned into its team and every player acts on its own
   observation.
2. The workers play the matches, each its batch at once in one vector env
   (``baselines.league.batch``); each side's replay sequences go to that agent's replay.
3. UpdateFitness: each result enters the decayed beta payoff table.
4. Inner loop: every agent that played runs the MPO updates its replay ratio owes.
5. Eligible -> Select (child = minimum Nash-averaging fitness, parent uniform) -> inherit
   networks -> Mutate(Crossover(theta^h)); the child's payoff counts are reset.
6. Every ``eval_every_steps``: each agent plays ``eval_matches`` against the held-out evaluator
   pool (never trained against) and Elo is updated; in BoxHead runs every
   ``snapshot_every_evals`` rounds the top agent is frozen into the pool (humanoid runs keep
   their held-out pool, ``baselines.league.humanoid_pool``).

Files in the workdir (all written atomically; resumable with ``resume=True``):
``config.json``, ``league.json`` (counters, theta^h, payoff counts, Elo, evaluator pool, RNG
states, logs), ``agents/agent_<i>.<n>.pt`` (networks, optimisers, replay: weights-only torch
files), ``evaluators/snapshot_<k>.safetensors|json``, and the reports ``elo.csv``,
``fitness.csv``, ``payoff.csv``, ``evolution.csv``, ``metrics.csv``, ``summary.json``,
``elo.png``, ``payoff.png``, ``policies/agent_<i>.safetensors|json`` (every agent at the last
checkpoint as one self-describing agent file with its critic, ``baselines.policy``: what the
analyses, the evaluators and the main command load), ``best_agent.safetensors|json`` (the top
agent by Elo, the same format) (and TensorBoard events under ``tb/`` if tensorboard is
installed).

What a kill loses: the round in flight (its matches and updates) and everything since the last
checkpoint (``checkpoint_every_matches``, default every round). Ray actors' own torch RNG
streams are not checkpointed, so a resumed Ray run is not bit-identical. With
``--backend ray`` a match worker that dies is replaced and its matches replayed; a learner
that dies is restarted from its file of the last checkpoint (losing its updates and replay
since then); both are counted in ``summary.json`` (``workers_replaced``,
``learners_replaced``).
"""

from __future__ import annotations

import csv
import functools
import importlib.util
import re
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import torch

from baselines.common.extras import install_hint
from baselines.common.files import (
    MAX_STATE_JSON_BYTES,
    atomic_path,
    inside,
    read_json,
    reading,
    remove_stale_temporaries,
    write_json,
)
from baselines.common.progress import progress, say
from baselines.league.agent import LeagueAgent, PolicyPrior, load_policy_snapshot
from baselines.league.elo import EloTable, top_k
from baselines.league.evaluators import available_evaluators, is_snapshot
from baselines.league.humanoid_pool import humanoid_evaluators, snapshots_join_pool
from baselines.league.match import sample_pair
from baselines.league.payoff import PayoffTable
from baselines.league.pbt import eligible, evolve, sample_hyperparameters
from baselines.league.worker import MatchWorker, make_backend
from baselines.mpo.actor import is_bounded
from baselines.mpo.config import MPOConfig
from baselines.mpo.football import football_observation_spec
from baselines.mpo.networks import PolicyNetwork
from baselines.stage3.config import Stage3Config

LEAGUE_FILE = "league.json"
CONFIG_FILE = "config.json"
#: The only files a run deletes: its own agent checkpoints and past opponents.
_AGENT_FILE = re.compile(r"agent_(\d+)\.(\d+)\.pt")
_PAST_FILE = re.compile(r"past/past_\d+\.safetensors")


def make_env(config: dict[str, Any], evaluation: bool = False) -> Any:
    """The football ParallelEnv of a run (in the NPMP latent space when a decoder is set)."""
    import football_env

    cfg = Stage3Config.from_dict(config)
    kwargs = cfg.env_kwargs(evaluation)
    if not cfg.decoder:
        return football_env.parallel_env(**kwargs)
    from wrappers import NPMPDecoder, NPMPLatentActionParallel

    decoder = NPMPDecoder.load(cfg.decoder_file())
    # The body the decoder was trained on, unless the config names one (then it must match).
    kwargs.setdefault("walker_version", str(decoder.metadata["walker_version"]))
    return NPMPLatentActionParallel(football_env.parallel_env(**kwargs), decoder)


def make_training_envs(config: dict[str, Any], num_matches: int) -> tuple[Any, Any]:
    """``num_matches`` training matches of a run in one ``FootballSelfPlayVectorEnv``
    (autoreset disabled), with the run's NPMP decoder (or None) to decode latent actions."""
    from gymnasium.vector import AutoresetMode

    from football_env.vector import FootballSelfPlayVectorEnv

    cfg = Stage3Config.from_dict(config)
    kwargs = cfg.env_kwargs(False)
    decoder = None
    if cfg.decoder:
        from wrappers import NPMPDecoder

        decoder = NPMPDecoder.load(cfg.decoder_file())
        kwargs.setdefault("walker_version", str(decoder.metadata["walker_version"]))
    envs = FootballSelfPlayVectorEnv(num_matches, autoreset_mode=AutoresetMode.DISABLED,
                                     **kwargs)
    return envs, decoder


def load_drill_priors(paths: Sequence[str], decoder: str | None = None) -> list[Any]:
    """Drill priors written by Stage 2 (``baselines.stage2.load_prior``, which checks that
    each was distilled through ``decoder``), as ``baselines.mpo.priors.PriorPolicy``
    callables; fails fast with a clear message when Stage 2 is not installed."""
    try:
        from baselines.stage2 import load_prior
    except ImportError as error:
        raise SystemExit(
            "drill priors need baselines.stage2.load_prior (Stage 2), which this checkout "
            f"does not have ({error}); run Stage 3 without --priors (e.g. BoxHead)") from error
    return [load_prior(p, decoder) for p in paths]


def mpo_config(config: Stage3Config, observation_space: Any) -> MPOConfig:
    return MPOConfig(**{**config.mpo, "observation_spec": football_observation_spec(
        observation_space), "channels": config.channels, "eval_every": 0,
        "checkpoint_every": 0, "seed": config.seed})


def _write_csv(path: Path, rows: Sequence[dict[str, Any]]) -> None:
    fields: list[str] = []
    for r in rows:
        fields += [k for k in r if k not in fields]
    with atomic_path(path) as tmp, open(tmp, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=fields)
        writer.writeheader()
        writer.writerows(rows)


def _tensorboard(logdir: Path, purge_step: int) -> Any:
    try:
        from torch.utils.tensorboard import SummaryWriter
    except ImportError:
        return None
    return SummaryWriter(str(logdir), purge_step=purge_step or None)


def load_config(path: Path) -> Stage3Config:
    """The ``config.json`` of a workdir; a ``ValueError`` naming the file and the problem
    (not JSON, a missing or unknown key, a value out of range)."""
    data = read_json(path, what="Stage 3 config")
    with reading(path, "Stage 3 config"):
        if not isinstance(data, dict):
            raise ValueError(f"expected a JSON object, got {type(data).__name__}")
        return Stage3Config.from_dict(data)


class Stage3Run:
    """One resumable Stage 3 run in ``workdir`` (see the module docstring)."""

    def __init__(self, config: Stage3Config, workdir: str | Path, resume: bool = False,
                 backend: str = "local", num_workers: int = 1, ray_address: str | None = None,
                 show_progress: bool = True) -> None:
        self.workdir = Path(workdir)
        self.workdir.mkdir(parents=True, exist_ok=True)
        remove_stale_temporaries(self.workdir)
        league_path = self.workdir / LEAGUE_FILE
        if league_path.exists() and not resume:
            raise FileExistsError(f"{self.workdir} already holds a Stage 3 run: pass --resume "
                                  "to continue it, or choose another --workdir")
        state = None
        if resume and league_path.exists():
            saved = load_config(self.workdir / CONFIG_FILE)
            # Budgets may be extended on resume; everything else comes from the saved run.
            saved.minutes, saved.max_env_steps = config.minutes, config.max_env_steps
            config = saved
            # checked before anything is built or written
            state = self._checked_state(read_json(league_path, MAX_STATE_JSON_BYTES,
                                                  "Stage 3 state"), config.population)
        elif config.missing_priors():  # a new run of the paper preset needs its priors
            raise ValueError(config.missing_priors())
        self.config = config
        write_json(self.workdir / CONFIG_FILE, config.to_dict())
        self.show_progress = show_progress
        self.backend = make_backend(backend, ray_address)
        self.env_fn = functools.partial(make_env, config.to_dict())
        probe = self.env_fn(False)
        agent0 = probe.possible_agents[0]
        self.observation_space = probe.observation_space(agent0)
        self.action_space = probe.action_space(agent0)
        self.walker_version = str(getattr(probe, "walker_version", "2020"))
        probe.close()
        self.mpo = mpo_config(config, self.observation_space)
        self.pbt = config.pbt()
        self.names = [f"agent_{i}" for i in range(config.population)]
        self.rng = np.random.default_rng(config.seed)
        torch.manual_seed(config.seed)
        self.thetas = [sample_hyperparameters(self.pbt, self.rng) for _ in self.names]
        self.prior_policies = self._priors()
        self.agents = [self._new_agent(k) for k in range(config.population)]
        self.workers = [self._new_worker(k) for k in range(max(1, num_workers))]
        self.payoff = PayoffTable(config.population, config.payoff_decay)
        self.elo = EloTable(config.elo_k, anchors=["random"])
        shaping = config.shaping_policies()  # held out of the default pool
        builtin = (humanoid_evaluators(config.team_size) if config.walker == "humanoid"
                   else available_evaluators(config.walker, config.team_size))
        pool = config.evaluators or [e for e in builtin if e not in shaping]
        self.pool: dict[str, str] = {n: n for n in pool}
        self.counters = {"env_steps": 0, "matches": 0, "rounds": 0, "steps_since_evolution": 0,
                         "evaluations": 0, "last_eval_steps": -1, "elapsed_s": 0.0,
                         "checkpoints": 0, "workers_replaced": 0, "learners_replaced": 0,
                         "snapshots": 0, "past_frozen": 0}
        self.logs: dict[str, list[dict[str, Any]]] = {
            "elo": [], "fitness": [], "evolution": [], "metrics": []}
        self.agent_files: list[str] = []
        self.past: list[str] = []  # frozen earlier agents (workdir-relative policy files)
        self._past_specs: list[dict[str, Any]] = []  # their policy specs, in that order
        self.on_round: Callable[[Stage3Run], None] | None = None  # test / monitoring hook
        self._start = time.monotonic()  # run() restarts the clock
        if state is not None:
            self._load(state)
        self.tb = _tensorboard(self.workdir / "tb", self.counters["env_steps"])

    # ------------------------------------------------------------------ construction
    def _priors(self) -> list[Any]:
        cfg = self.config
        priors = load_drill_priors(cfg.priors, cfg.decoder_file()) if cfg.use_priors else []
        if cfg.regularise_to and cfg.use_prior_kl:
            policy, _ = load_policy_snapshot(cfg.regularise_to, self.observation_space,
                                             self.action_space)
            priors.append(PolicyPrior(policy))
        return priors

    def _new_worker(self, k: int) -> Any:
        return self.backend.create(MatchWorker, self.env_fn, self.config.seed + 7919 * (k + 1),
                                   functools.partial(make_training_envs, self.config.to_dict()))

    def _new_agent(self, k: int) -> Any:
        return self.backend.create(LeagueAgent, self.names[k], self.observation_space,
                                   self.action_space, self.mpo, self.thetas[k],
                                   self.prior_policies, self.config.seed * 1000 + k)

    def _restored_agent(self, k: int) -> Any:
        """A new learner ``k`` from ``agents/<name>.<n>.pt`` of the last checkpoint (a fresh
        agent before the first): what the dead one learned and stored since then is lost."""
        agent = self._new_agent(k)
        if self.agent_files:
            self.backend.call(agent, "load", str(self.workdir / "agents" / self.agent_files[k]))
            self.backend.call(agent, "set_hyperparameters", self.thetas[k])
        return agent

    def _call(self, k: int, method: str, *args: Any) -> Any:
        return self._map_agents([(k, method, args)])[0]

    def _map_agents(self, calls: Sequence[tuple[int, str, tuple]]) -> list[Any]:
        """Runs calls on the agents (learners); a dead learner is restored from the last
        checkpoint and the calls resubmitted. Every agent method mapped is safe to repeat."""
        return self._resilient(
            lambda: self.backend.map([(self.agents[k], m, a) for k, m, a in calls]),
            self.agents, self._restored_agent, "learners_replaced")

    def _map_workers(self, calls: Sequence[tuple[str, tuple]]) -> list[Any]:
        """Runs calls round-robin on the workers; a dead worker is replaced and its calls
        resubmitted."""
        return self._resilient(
            lambda: self.backend.map([(self.workers[c % len(self.workers)], m, a)
                                      for c, (m, a) in enumerate(calls)]),
            self.workers, self._new_worker, "workers_replaced")

    def _resilient(self, submit: Callable[[], list[Any]], actors: list[Any],
                   replace: Callable[[int], Any], counter: str) -> list[Any]:
        """``submit()``; when an actor of ``actors`` died (``backend.is_failure``), every dead
        one is replaced in place by ``replace(k)`` (counted in ``counters[counter]``) and the
        calls resubmitted, up to 3 times."""
        for attempt in range(4):
            try:
                return submit()
            except Exception as error:  # noqa: BLE001 - re-raised unless an actor died
                if attempt == 3 or not self.backend.is_failure(error):
                    raise
            for k, actor in enumerate(actors):
                try:
                    self.backend.call(actor, "ping")
                except Exception as error:  # noqa: BLE001
                    if not self.backend.is_failure(error):
                        raise
                    actors[k] = replace(k)
                    self.counters[counter] += 1
        raise AssertionError("unreachable")

    # ------------------------------------------------------------------ the loop
    def elapsed(self) -> float:
        return self.counters["elapsed_s"] + (time.monotonic() - self._start)

    def done(self) -> bool:
        cfg = self.config
        if cfg.max_env_steps and self.counters["env_steps"] >= cfg.max_env_steps:
            return True
        return self.elapsed() >= cfg.minutes * 60.0

    def run(self) -> dict[str, Any]:
        """Trains until the budget is spent; returns the summary (also ``summary.json``)."""
        self._start = time.monotonic()
        c, cfg = self.counters, self.config
        total = cfg.max_env_steps or None
        bar = progress(total=total, initial=min(c["env_steps"], total or c["env_steps"]),
                       desc="stage3", unit="step", disable=not self.show_progress)
        if c["evaluations"] == 0:
            self.evaluate()
            self.checkpoint(plots=True)
        while not self.done():
            before = c["env_steps"]
            self.play_round()
            bar.update(c["env_steps"] - before)
            best = max(self.elo.rating(n) for n in self.names)
            bar.set_postfix(top_elo=f"{best:.0f}", matches=c["matches"])
            if self.on_round is not None:
                self.on_round(self)
        bar.close()
        if c["last_eval_steps"] != c["env_steps"]:
            self.evaluate()
        self.checkpoint(plots=True)
        self.export_best()
        return self.summary()

    def export_best(self) -> Path:
        """The top agent by Elo as ``best_agent.safetensors|json`` (contract 4 policy file)."""
        name = top_k(self.elo.ratings, self.names, 1)[0][0]
        return self._freeze(name, "best_agent.safetensors")

    def _bot_index(self, b: int) -> int:
        """The pair index of ``training_bots[b]`` (after every possible past opponent's)."""
        return self.config.population + self.config.max_past_opponents + b

    def _pairs(self, n: int) -> list[tuple[int, int]]:
        """``n`` training pairs (home, away): agents uniformly with replacement (Sec. 4.1);
        with ``past_opponents``, that share of the away teams are frozen earlier agents,
        numbered ``population + i`` for ``self.past[i]``; then with ``bot_opponents``, that
        share are training bots, numbered by :meth:`_bot_index`."""
        cfg = self.config
        pairs = [sample_pair(cfg.population, self.rng) for _ in range(n)]
        if cfg.past_opponents > 0 and self.past:
            past = self.rng.random(n) < cfg.past_opponents
            pairs = [(i, cfg.population + int(self.rng.integers(len(self.past))) if p else j)
                     for (i, j), p in zip(pairs, past)]
        if cfg.bot_opponents > 0:
            bot = self.rng.random(n) < cfg.bot_opponents
            pairs = [(i, self._bot_index(int(self.rng.integers(len(cfg.training_bots))))
                      if b else j) for (i, j), b in zip(pairs, bot)]
        return pairs

    def _opponent_spec(self, k: int) -> dict[str, Any]:
        """The policy spec of non-member ``k``: a past opponent's or a training bot's."""
        first_bot = self._bot_index(0)
        if k >= first_bot:
            return {"opponent": self.config.training_bots[k - first_bot]}
        return self._past_specs[k - self.config.population]

    def play_round(self) -> None:
        c, cfg = self.counters, self.config
        t0 = time.monotonic()
        per_worker = cfg.matches_per_worker
        pairs = self._pairs(len(self.workers) * per_worker)
        players = sorted({k for pair in pairs for k in pair})
        involved = [k for k in players if k < cfg.population]
        specs = dict(zip(involved, self._map_agents([(k, "policy_spec", ()) for k in involved])))
        specs.update({k: self._opponent_spec(k) for k in players if k >= cfg.population})
        seeds = [cfg.seed * 1_000_003 + c["matches"] + m for m in range(len(pairs))]
        calls = []
        for w in range(len(self.workers)):
            batch = pairs[w * per_worker:(w + 1) * per_worker]
            agents = sorted({k for pair in batch for k in pair})
            calls.append(("train_matches", (
                [specs[k] for k in agents],
                [(agents.index(i), agents.index(j)) for i, j in batch],
                seeds[w * per_worker:(w + 1) * per_worker])))
        reports = [rep for batch in self._map_workers(calls) for rep in batch]
        round_steps = 0
        channel_returns: list[list[float]] = []
        for (i, j), rep in zip(pairs, reports):
            if j < cfg.population:
                self.payoff.record(i, j, rep.result)
            for side, k in enumerate((i, j)):
                if k < cfg.population:
                    self._call(k, "add_experience", rep.sequences[side], rep.env_steps[side])
                    channel_returns.append(rep.channel_returns[side])
            round_steps += sum(rep.env_steps)
            c["matches"] += 1
        c["env_steps"] += round_steps
        c["steps_since_evolution"] += round_steps
        c["rounds"] += 1
        stats = self._map_agents([(k, "learn", ()) for k in involved])
        row: dict[str, Any] = {"env_steps": c["env_steps"], "elapsed_s": round(self.elapsed(), 2),
                               "matches": c["matches"],
                               "steps_per_s": round(round_steps / max(time.monotonic() - t0,
                                                                      1e-9), 2),
                               "updates": sum(s["updates"] for s in stats)}
        for key in ("critic_loss", "prior_kl"):
            vals = [s[key] for s in stats if key in s]
            if vals:
                row[key] = float(np.mean(vals))
        for ch, value in zip(self.mpo.channels, np.mean(channel_returns, axis=0)):
            row[f"return/{ch.name}"] = round(float(value), 5)
        against_bots = [rep for (_, j), rep in zip(pairs, reports) if j >= self._bot_index(0)]
        if against_bots:  # the home agents' mean result and goal difference against them
            row["bot_matches"] = len(against_bots)
            row["result_vs_bots"] = round(float(np.mean([r.result for r in against_bots])), 4)
            row["goal_diff_vs_bots"] = round(float(np.mean(
                [r.score[0] - r.score[1] for r in against_bots])), 4)
        self.logs["metrics"].append(row)
        if self.tb is not None:
            for key, value in row.items():
                if key != "env_steps":
                    self.tb.add_scalar(key, value, c["env_steps"])
        if eligible(c["steps_since_evolution"], self.pbt):
            self.evolve()
        evaluated = c["env_steps"] - max(c["last_eval_steps"], 0) >= cfg.eval_every_steps
        if evaluated:
            self.evaluate()
        if evaluated or c["rounds"] % max(1, cfg.checkpoint_every_matches
                                          // len(pairs)) == 0:
            self.checkpoint(plots=evaluated)

    def evolve(self) -> None:
        """One PBT event (Algorithm 1, lines 14-17) on Nash-averaging fitness; none while
        every agent is equally fit (``pbt.select``), retried after the next round."""
        c = self.counters
        nash, fitness = self.payoff.fitness()
        event = evolve(fitness, self.thetas, self.pbt, self.rng)
        if event is None:  # all equally fit: try again after the next matches
            return
        child, parent, theta = event
        self._call(child, "inherit_state", self._call(parent, "learner_state"))
        self._call(child, "set_hyperparameters", theta)
        self.thetas[child] = theta
        self.payoff.reset_agent(child)
        self.elo.set(self.names[child], self.elo.rating(self.names[parent]))
        self.logs["evolution"].append({"env_steps": c["env_steps"], "child": self.names[child],
                                       "parent": self.names[parent],
                                       "child_fitness": round(float(fitness[child]), 4),
                                       "parent_fitness": round(float(fitness[parent]), 4),
                                       **{k: round(v, 6) for k, v in theta.items()}})
        c["steps_since_evolution"] = 0

    def _pool_spec(self, spec: str) -> str:
        return str(self.workdir / spec) if is_snapshot(spec) else spec

    def evaluate(self) -> None:
        """Elo round: every agent against the evaluator pool (Sec. 4.2)."""
        c, cfg = self.counters, self.config
        pool = list(self.pool.items())
        specs = self._map_agents([(k, "policy_spec", ()) for k in range(cfg.population)])
        calls, keys = [], []
        for k in range(cfg.population):
            for m in range(cfg.eval_matches):
                name, spec = pool[m % len(pool)]
                home = (m // len(pool)) % 2 == 0
                seed = 10_000_019 + cfg.seed * 7_919 + c["evaluations"] * 100_003 + m
                calls.append(("eval_match", (specs[k], self._pool_spec(spec), home, seed)))
                keys.append((k, name))
        results = self._map_workers(calls)
        goal_diff: dict[tuple[str, str], list[int]] = {}
        for (k, name), (result, diff) in zip(keys, results):
            self.elo.record(self.names[k], name, result)
            goal_diff.setdefault((self.names[k], name), []).append(diff)
        c["evaluations"] += 1
        c["last_eval_steps"] = c["env_steps"]
        nash, fitness = self.payoff.fitness()
        for k, name in enumerate(self.names):
            self.logs["fitness"].append({"env_steps": c["env_steps"], "agent": name,
                                         "fitness": round(float(fitness[k]), 5),
                                         "nash": round(float(nash[k]), 5)})
        for name in [*self.names, *self.pool]:
            kind = "agent" if name in self.names else "evaluator"
            row = {"env_steps": c["env_steps"], "elapsed_s": round(self.elapsed(), 2),
                   "player": name, "kind": kind, "elo": round(self.elo.rating(name), 2)}
            for evaluator in self.pool:
                diffs = goal_diff.get((name, evaluator))
                if diffs:
                    row[f"goal_diff/{evaluator}"] = round(float(np.mean(diffs)), 4)
            self.logs["elo"].append(row)
        best = top_k(self.elo.ratings, self.names, 3)
        if self.tb is not None:
            self.tb.add_scalar("elo/top1", best[0][1], c["env_steps"])
            self.tb.add_scalar("elo/top3_mean", float(np.mean([r for _, r in best])),
                               c["env_steps"])
        if (cfg.snapshot_every_evals and snapshots_join_pool(cfg.walker)
                and c["evaluations"] % cfg.snapshot_every_evals == 0):
            self._snapshot(best[0][0])
        if cfg.past_opponents > 0:
            self._freeze_past(best[0][0])

    def _freeze(self, name: str, rel: str, critic: bool = True) -> Path:
        """Exports agent ``name`` to ``workdir / rel`` as one agent file (``baselines.policy``):
        policy, (with ``critic``) its multi-channel critic, the decoder it acts through."""
        from baselines.mpo.actor import policy_weights
        from baselines.mpo.networks import CriticNetwork
        from baselines.policy import export_policy

        c, cfg = self.counters, self.config
        spec = self._call(self.names.index(name), "policy_spec", critic)
        config = MPOConfig.from_dict(spec["config"])
        size, bounded = int(np.prod(self.action_space.shape)), is_bounded(self.action_space)
        policy = PolicyNetwork(self.observation_space, size, config, bounded=bounded)
        policy.load_state_dict(policy_weights(spec["weights"]))
        critic_net = None
        if critic:
            critic_net = CriticNetwork(self.observation_space, size, config, bounded=bounded)
            critic_net.load_state_dict(spec["critic"])
        if cfg.decoder and not hasattr(self, "_decoder_ref"):
            from baselines.policy.decoders import decoder_reference

            self._decoder_ref = decoder_reference(cfg.decoder_file())
        return export_policy(
            self.workdir / rel, policy, self.action_space, walker=cfg.walker,
            walker_version=self.walker_version, decoder=getattr(self, "_decoder_ref", None),
            critic=critic_net,
            provenance={"stage": 3, "run": str(self.workdir.resolve()), "agent": name,
                        "env_steps": c["env_steps"], "generation": cfg.generation,
                        "preset": cfg.preset, "ablation": cfg.ablation},
            metadata={"agent": name, "env_steps": c["env_steps"], "team_size": cfg.team_size,
                      "elo": round(self.elo.rating(name), 1)})

    def _snapshot(self, name: str) -> None:
        """Freezes agent ``name`` into the evaluator pool (keeping ``max_snapshots``)."""
        c = self.counters
        snap = f"snapshot_{c['snapshots']}"
        rel = f"evaluators/{snap}.safetensors"
        self._freeze(name, rel, critic=False)
        self.pool[snap] = rel
        self.elo.set(snap, self.elo.rating(name))
        c["snapshots"] += 1
        snapshots = [n for n in self.pool if n.startswith("snapshot_")]
        for old in snapshots[:-self.config.max_snapshots]:
            del self.pool[old]

    def _freeze_past(self, name: str) -> None:
        """Freezes agent ``name`` as a past training opponent (``past_opponents``), keeping
        the newest ``max_past_opponents``; its file lets a resumed run have it back."""
        k = self.counters["past_frozen"]
        rel = f"past/past_{k}.safetensors"
        self._freeze(name, rel, critic=False)
        self.past.append(rel)
        self._past_specs.append(self._call(self.names.index(name), "policy_spec"))
        self.counters["past_frozen"] = k + 1
        from baselines.policy import policy_paths

        keep = self.config.max_past_opponents
        for old in self.past[:-keep]:  # the file goes with the opponent
            for path in policy_paths(self.workdir / old):
                path.unlink(missing_ok=True)
        self.past, self._past_specs = self.past[-keep:], self._past_specs[-keep:]

    def _load_past(self, rel: str) -> dict[str, Any]:
        """A past opponent's policy spec from its file."""
        from safetensors.torch import load_file

        from baselines.policy import policy_paths

        weights, meta_path = policy_paths(self.workdir / rel)
        meta = read_json(meta_path, what="policy metadata")
        with reading(meta_path, "policy metadata"):
            config = MPOConfig.from_dict(meta["mpo_config"]).to_dict()
        with reading(weights, "policy weights file"):
            return {"config": config, "weights": load_file(str(weights))}

    # ------------------------------------------------------------------ files
    def checkpoint(self, plots: bool = False) -> None:
        """Agents, then ``league.json`` naming them, then the reports (plots on request)."""
        c = self.counters
        c["elapsed_s"] = self.elapsed()
        self._start = time.monotonic()
        n = c["checkpoints"] + 1
        folder = self.workdir / "agents"
        folder.mkdir(exist_ok=True)
        states = self._map_agents([(k, "state_dict", (self.config.checkpoint_replay,))
                                   for k in range(self.config.population)])
        files = []
        for name, state in zip(self.names, states):
            path = folder / f"{name}.{n}.pt"
            with atomic_path(path) as tmp:
                torch.save(state, tmp)
            files.append(path.name)
        c["checkpoints"] = n
        old, self.agent_files = self.agent_files, files
        write_json(self.workdir / LEAGUE_FILE, self._state())
        for f in old:  # only after league.json names the new files
            (folder / f).unlink(missing_ok=True)
        for name in self.names:  # every agent as its agent file (module docstring)
            self._freeze(name, f"policies/{name}.safetensors")
        self.write_reports(plots)

    def _state(self) -> dict[str, Any]:
        return {
            "counters": self.counters,
            "thetas": self.thetas,
            "payoff": self.payoff.state_dict(),
            "elo": self.elo.state_dict(),
            "pool": self.pool,
            "rng": self.rng.bit_generator.state,
            "torch_rng": torch.get_rng_state().tolist(),
            "agent_files": self.agent_files,
            "past": self.past,
            "logs": self.logs,
        }

    def _checked_state(self, state: Any, population: int) -> dict[str, Any]:
        """``league.json`` (``state``) interpreted and checked, changing nothing: a missing
        key, a wrong value or a path leading out of the workdir is a ``ValueError`` naming
        the file. Files it names are read, and later deleted, only inside the workdir and
        only under the names a run gives them."""
        with reading(self.workdir / LEAGUE_FILE, "Stage 3 state"):
            if not isinstance(state, dict):
                raise ValueError(f"expected a JSON object, got {type(state).__name__}")
            counters = dict(state["counters"])
            if not all(isinstance(v, (int, float)) and not isinstance(v, bool)
                       for v in counters.values()):
                raise ValueError(f"counters must be numbers, got {counters}")
            agent_files = [self._checked_agent_file(k, f)
                           for k, f in enumerate(state["agent_files"])]
            if agent_files and len(agent_files) != population:
                raise ValueError(f"{len(agent_files)} agent files for a population of "
                                 f"{population}")
            thetas = [dict(t) for t in state["thetas"]]
            if len(thetas) != population:
                raise ValueError(f"{len(thetas)} thetas for a population of {population}")
            rng = np.random.default_rng()
            rng.bit_generator.state = state["rng"]
            torch_rng = np.asarray(state["torch_rng"])
            size = len(torch.get_rng_state())
            if (torch_rng.shape != (size,) or torch_rng.dtype.kind not in "iu"
                    or torch_rng.min() < 0 or torch_rng.max() > 255):
                raise ValueError(f"torch_rng must be {size} bytes (integers in [0, 255])")
            payoff = PayoffTable.from_state_dict(state["payoff"])
            square = (population, population)
            if payoff.wins.shape != square or payoff.losses.shape != square or not (
                    np.isfinite(payoff.wins).all() and np.isfinite(payoff.losses).all()):
                raise ValueError(f"payoff wins and losses must be finite {square} tables")
            return {
                "counters": counters, "agent_files": agent_files, "thetas": thetas,
                "past": [self._checked_past_file(rel) for rel in state.get("past", [])],
                "pool": {str(n): self._checked_pool_spec(spec)
                         for n, spec in state["pool"].items()},
                "payoff": payoff,
                "elo": EloTable.from_state_dict(state["elo"]),
                "logs": {str(k): list(v) for k, v in state["logs"].items()},
                "rng": rng.bit_generator.state,
                "torch_rng": torch.tensor(torch_rng, dtype=torch.uint8),
            }

    def _load(self, state: dict[str, Any]) -> None:
        """Restores a state checked by :meth:`_checked_state`."""
        self._past_specs = [self._load_past(rel) for rel in state["past"]]
        self.counters.update(state["counters"])
        self.thetas, self.payoff, self.elo = state["thetas"], state["payoff"], state["elo"]
        self.pool, self.past = state["pool"], state["past"]
        self.logs.update(state["logs"])
        self.rng.bit_generator.state = state["rng"]
        torch.set_rng_state(state["torch_rng"])
        self.agent_files = state["agent_files"]
        self._map_agents([(k, "load", (str(self.workdir / "agents" / f),))
                          for k, f in enumerate(self.agent_files)])

    def _checked_agent_file(self, k: int, name: Any) -> str:
        """``name`` if it is agent ``k``'s checkpoint name (``agent_<k>.<n>.pt``) and
        stays in ``agents/``; else a ``ValueError``."""
        match = _AGENT_FILE.fullmatch(name) if isinstance(name, str) else None
        if match is None or int(match.group(1)) != k:
            raise ValueError(f"agent_files[{k}] {name!r} is not agent_{k}.<n>.pt")
        inside(self.workdir / "agents", name, f"agent_files[{k}]")
        return name

    def _checked_past_file(self, rel: Any) -> str:
        """``rel`` if it names a past opponent (``past/past_<k>.safetensors``) inside the
        workdir; else a ``ValueError``."""
        if not (isinstance(rel, str) and _PAST_FILE.fullmatch(rel)):
            raise ValueError(f"past entry {rel!r} is not past/past_<k>.safetensors")
        inside(self.workdir, rel, "past entry")
        return rel

    def _checked_pool_spec(self, spec: Any) -> str:
        """An evaluator of the pool: a bot's name, or a snapshot file inside the workdir."""
        if not isinstance(spec, str):
            raise ValueError(f"pool entry {spec!r} must be a string")
        if is_snapshot(spec):
            inside(self.workdir, spec, "pool entry")
        return spec

    def summary(self) -> dict[str, Any]:
        c = self.counters
        nash, fitness = self.payoff.fitness()
        summary = {
            "env_steps": c["env_steps"], "matches": c["matches"],
            "evaluations": c["evaluations"], "elapsed_s": round(c["elapsed_s"], 1),
            "workers_replaced": c["workers_replaced"],
            "learners_replaced": c["learners_replaced"],
            "top3": [{"agent": n, "elo": round(r, 1)} for n, r in
                     top_k(self.elo.ratings, self.names, 3)],
            "fitness": dict(zip(self.names, np.round(fitness, 4).tolist())),
            "nash": dict(zip(self.names, np.round(nash, 4).tolist())),
            "evaluator_elo": {n: round(self.elo.rating(n), 1) for n in self.pool},
        }
        write_json(self.workdir / "summary.json", summary)
        return summary

    def write_reports(self, plots: bool = True) -> None:
        """CSV tables (and PNG plots, when matplotlib is installed) of everything logged so
        far, rewritten atomically."""
        from baselines.league.plots import plot_elo, plot_payoff

        if plots and importlib.util.find_spec("matplotlib") is None:
            if not getattr(self, "_warned_plots", False):
                say(f"stage3: no PNG plots without matplotlib ({install_hint('analysis')}); "
                    "the CSV tables are written")
                self._warned_plots = True
            plots = False
        for name in ("elo", "fitness", "evolution", "metrics"):
            _write_csv(self.workdir / f"{name}.csv", self.logs[name])
        m = self.payoff.payoff()
        _write_csv(self.workdir / "payoff.csv",
                   [{"agent": a, **{b: round(float(m[i, j]), 4) for j, b in
                                    enumerate(self.names)}} for i, a in enumerate(self.names)])
        if plots and self.logs["elo"]:
            plot_elo(self.logs["elo"], self.workdir / "elo.png")
        if plots:
            plot_payoff(m, self.names, self.workdir / "payoff.png")
        if self.tb is not None:
            self.tb.flush()

    def close(self) -> None:
        if self.tb is not None:
            self.tb.close()
        self.backend.shutdown()
