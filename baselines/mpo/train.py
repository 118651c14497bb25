"""Training loop: a Gymnasium vector env -> Actor -> SequenceAdder -> replay -> Learner.

``num_envs`` independent agents are stepped in lock-step through one
``gymnasium.vector.VectorEnv``, acting in one batched forward pass. Acting, replay and learning
only talk through ``Actor.act``/``Actor.load_policy``, ``SequenceReplay.add``/``sample`` and
``Learner.step``, so they run either in this process one after another (the synchronous loop,
exact and seeded; the default) or, with ``MPOConfig.parallel``, with the replay and the learner
in a learner process and a rate limiter holding the replay ratio (``baselines.mpo.parallel``).
Torch threads are set for the duration of ``train`` (``parallel.learner_threads``).

Environments (:func:`make_vector_env`): this suite's ids (football and drills) are built by
``gym.make_vec``, which steps their copies in native threads in one process
(``football_env.vector``, ``drills.vector``); any other id or a factory runs in Gymnasium's
``SyncVectorEnv``. Autoreset is disabled: the trainer resets an
ended env itself with the seed ``seed + 1000 i + episodes``, so the trajectories are those of
``num_envs`` single envs with those seeds whichever vector env steps them.

Replay ratio bookkeeping: the number of learner updates due is a pure function of the number
of environment steps (``updates_due``), so a run resumed from a checkpoint performs exactly the
updates an uninterrupted run would (and a parallel run as many updates as a synchronous one).

Checkpoints (``checkpoint.pt``) hold plain types and tensors only (the config as JSON, replay
arrays as tensors) and are read with ``torch.load(weights_only=True)``, so a crafted file cannot
run code. What a resume restores and what it cannot:

* restored exactly: learner (networks, targets, duals, optimisers), replay, counters, history,
  the replay-sampling, torch and actor RNGs;
* not stored: the environments' internal state, the in-flight observations, the actors'
  recurrent state and the adders' partial sequences. A resumed run therefore starts a new
  episode in every env (seeded ``seed + 1000 i + episodes``, as after any episode end).

So that this loses nothing, a due checkpoint is written at the first step where *every* env has
just ended its episode (always the case soon with ``num_envs=1``); such a checkpoint is marked
``exact`` and a run resumed from it equals the uninterrupted run (same parameters). If no common
episode end comes within a further ``checkpoint_every`` steps (several envs, long episodes), the
checkpoint is written mid-episode, marked inexact, and resuming from it warns; so does the
final checkpoint of ``train()`` unless its last step ended every episode. Resumed from such a
checkpoint, the interrupted episodes are cut short (their partial sequences and final
transitions are lost) and later episodes see different seeds than in an uninterrupted run.

A checkpoint made with a different configuration (seed, batch size, networks, ...) is refused:
only ``RESUMABLE_CONFIG_CHANGES`` may differ.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import os
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from operator import itemgetter
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from gymnasium.vector import AutoresetMode

from baselines.common.files import atomic_path, remove_stale_temporaries
from baselines.common.progress import progress as progress_bar
from baselines.mpo.actor import Actor
from baselines.mpo.config import ENV_REWARD, MPOConfig, RewardChannel
from baselines.mpo.learner import Learner
from baselines.mpo.networks import map_obs
from baselines.mpo.priors import PriorPolicy
from baselines.mpo.replay import SequenceAdder, SequenceReplay
from football_env import VECTOR_ENTRY_POINTS
from football_env.rewards import channel_key

CHECKPOINT_NAME = "checkpoint.pt"
CHECKPOINT_FORMAT = "humanoid-football/mpo-checkpoint/2"
#: Config fields a resumed run may change (they do not affect what is learned).
RESUMABLE_CONFIG_CHANGES = frozenset({"eval_every", "eval_episodes", "checkpoint_every",
                                      "parallel", "weights_period", "learner_threads"})


@functools.lru_cache(maxsize=128)
def _reward_sources(channels: tuple[RewardChannel, ...]) -> tuple[str | None, ...]:
    """Per channel: its info key ``reward_<name>``, or None for ``ENV_REWARD`` (the env's
    scalar reward). Computed once per channel tuple, not on every step."""
    return tuple(None if ch.name == ENV_REWARD else channel_key(ch.name) for ch in channels)


def extract_rewards(
    reward: float | np.ndarray, info: Mapping[str, Any], channels: Sequence[RewardChannel]
) -> np.ndarray:
    """Per-channel rewards: the env's ``reward`` for the channel named ``ENV_REWARD``
    (``"reward"``), else the info's flat key ``rewards.channel_key(name)``
    (``info["reward_<name>"]``). ``ENV_REWARD`` always means the env's reward: an env
    channel literally named ``"reward"`` (info key ``reward_reward``) is not read for it.

    One env step (a scalar reward and its info) gives ``[C]``; a vector env step (rewards
    ``[N]`` and Gymnasium's batched infos, every key an ``[N]`` array) gives ``[N, C]``."""
    sources = _reward_sources(tuple(channels))
    columns = []
    for i, key in enumerate(sources):
        if key is not None and key not in info:
            raise KeyError(f"reward channel {channels[i].name!r}: no info[{key!r}]")
        columns.append(reward if key is None else info[key])
    return np.stack(np.broadcast_arrays(*columns), axis=-1).astype(np.float32)


def make_vector_env(env: str | Callable[[], gym.Env], num_envs: int,
                    env_kwargs: Mapping[str, Any] | None = None) -> gym.vector.VectorEnv:
    """``num_envs`` copies of ``env`` (an id with keywords ``env_kwargs``, or a factory) with
    autoreset disabled: this suite's ids (``football_env.VECTOR_ENTRY_POINTS``) through
    ``gym.make_vec`` and their ``vector_entry_point`` (native threads, one process), anything
    else through Gymnasium's ``SyncVectorEnv``."""
    mode = AutoresetMode.DISABLED
    kwargs = dict(env_kwargs or {})
    if isinstance(env, str):
        if env in VECTOR_ENTRY_POINTS:
            return gym.make_vec(env, num_envs, vectorization_mode="vector_entry_point",
                                autoreset_mode=mode, **kwargs)
        env = functools.partial(gym.make, env, **kwargs)
    elif kwargs:
        raise ValueError("env_kwargs go with an env id, not a factory")
    return gym.vector.SyncVectorEnv([env] * num_envs, autoreset_mode=mode)


def updates_due(env_steps: int, config: MPOConfig) -> int:
    """Learner steps owed after ``env_steps``: replay_ratio sampled transitions per env step."""
    per_update = config.batch_size * config.sequence_length
    return int(max(0, env_steps - config.min_replay_size) * config.replay_ratio // per_update)


def save_atomic(obj: Any, path: str | os.PathLike[str]) -> None:
    """``torch.save`` through ``baselines.common.files.atomic_path`` (fsynced before the rename)."""
    with atomic_path(path) as tmp, open(tmp, "wb") as f:
        torch.save(obj, f)
        f.flush()
        os.fsync(f.fileno())


def config_differences(stored: dict[str, Any], current: dict[str, Any]) -> list[str]:
    """``field: stored -> current`` for every config field that differs (JSON-normalised)."""
    stored, current = json.loads(json.dumps(stored)), json.loads(json.dumps(current))
    return [f"{k}: {stored.get(k)!r} -> {current.get(k)!r}"
            for k in sorted(set(stored) | set(current)) if stored.get(k) != current.get(k)]


@dataclass
class Counters:
    env_steps: int = 0
    learner_steps: int = 0
    episodes: int = 0
    sequences_added: int = 0


@dataclass
class History:
    evals: list[tuple[int, float]] = field(default_factory=list)  # (env_steps, mean return)
    train_returns: list[tuple[int, float]] = field(default_factory=list)


class Trainer:
    """Runs MPO on ``config.num_envs`` copies of an environment, with checkpoint/resume.

    ``env``: a Gymnasium id with keywords ``env_kwargs`` (the suite's ids step their copies
    in threads, see :func:`make_vector_env`) or a factory of single envs; ``eval_env_fn``
    builds the evaluation env (default: one more such env)."""

    def __init__(
        self,
        env: str | Callable[[], gym.Env],
        config: MPOConfig,
        checkpoint_dir: str | os.PathLike[str] | None = None,
        priors: Sequence[PriorPolicy] = (),
        eval_env_fn: Callable[[], gym.Env] | None = None,
        env_kwargs: Mapping[str, Any] | None = None,
    ) -> None:
        self.config = config
        torch.manual_seed(config.seed)
        self.envs = make_vector_env(env, config.num_envs, env_kwargs)
        if eval_env_fn is None:
            eval_env_fn = (functools.partial(gym.make, env, **(env_kwargs or {}))
                           if isinstance(env, str) else env)
        self.eval_env = eval_env_fn()
        obs_space, act_space = self.envs.single_observation_space, self.envs.single_action_space
        if not isinstance(act_space, gym.spaces.Box):
            raise TypeError("MPO here supports Box action spaces only")
        self.priors = list(priors)
        self.learner = Learner(obs_space, act_space, config, priors)
        self.actor = Actor(obs_space, act_space, config, seed=config.seed)
        self.actor.load_policy(self.learner.policy_state_dict())
        self.replay = SequenceReplay(config.replay_capacity)
        self.adders = [
            SequenceAdder(config.stored_length, config.sequence_period)
            for _ in range(config.num_envs)
        ]
        self.rng = np.random.default_rng(config.seed)
        self.counters = Counters()
        self.history = History()
        self.last_stats: dict[str, float] = {}
        self.checkpoint_path = Path(checkpoint_dir) / CHECKPOINT_NAME if checkpoint_dir else None
        if self.checkpoint_path is not None:
            remove_stale_temporaries(self.checkpoint_path.parent)
            if self.checkpoint_path.exists():
                self.load_checkpoint(self.checkpoint_path)

    # ----------------------------------------------------------------------------- acting
    def _episode_seed(self, i: int) -> int:
        """The seed of env ``i``'s next episode."""
        return self.config.seed + 1_000 * i + self.counters.episodes

    def close(self) -> None:
        """Closes the environments (and the vector env's threads)."""
        self.envs.close()
        self.eval_env.close()

    def evaluate(self, episodes: int) -> float:
        """Mean undiscounted env return of the deterministic (mean) policy."""
        returns = []
        for e in range(episodes):
            obs, _ = self.eval_env.reset(seed=10_000_000 + self.config.seed * 1_000 + e)
            state, total, done = self.actor.initial_state(1), 0.0, False
            while not done:
                out = self.actor.act(map_obs(obs, lambda x: x[None]), state, deterministic=True)
                state = out.state
                obs, r, term, trunc, _ = self.eval_env.step(out.env_action[0])
                total += float(r)
                done = term or trunc
            returns.append(total)
        return float(np.mean(returns))

    def train(
        self,
        total_env_steps: int,
        progress: bool = True,
        callback: Callable[[Trainer], None] | None = None,
    ) -> History:
        """Trains until ``total_env_steps`` (counting steps already done before a resume).

        With ``config.parallel`` the learner and the replay run in a learner process for the
        duration of the call (``baselines.mpo.parallel``); on return, and before every
        checkpoint, their state is copied back into :attr:`learner` and :attr:`replay`, which
        are stale in between."""
        cfg, c = self.config, self.counters
        n = self.envs.num_envs
        obs, _ = self.envs.reset(seed=[self._episode_seed(i) for i in range(n)])
        state = self.actor.initial_state(n)
        ep_return = np.zeros(n)
        bar = progress_bar(total=total_env_steps, initial=c.env_steps, disable=not progress,
                           desc="mpo", unit="step", dynamic_ncols=True)
        due_since: int | None = None  # env steps when a checkpoint fell due, if pending
        at_episode_ends: bool | None = None  # did the last step end every env's episode?
        from baselines.mpo.parallel import LearnerProcess, learner_threads, to_bytes

        remote, threads = None, torch.get_num_threads()
        if cfg.parallel and c.env_steps < total_env_steps:
            remote = LearnerProcess(self.envs.single_observation_space,
                                    self.envs.single_action_space, cfg, self.priors,
                                    to_bytes(self._learner_state()))
            torch.set_num_threads(1)  # The actor's share; the learner has the other cores.
        else:
            torch.set_num_threads(learner_threads(cfg))
        try:
            while c.env_steps < total_env_steps:
                out = self.actor.act(obs, state)
                next_obs, reward, term, trunc, infos = self.envs.step(out.env_action)
                rewards = extract_rewards(reward, infos, cfg.channels)
                done = np.logical_or(term, trunc)
                seeds: list[int | None] = [None] * n
                ep_return += reward
                new: list[dict[str, np.ndarray]] = []
                for i in range(n):
                    row = [s[i].numpy() for s in state]
                    seqs = self.adders[i].add(map_obs(obs, itemgetter(i)), row, out.action[i],
                                              out.log_prob[i], rewards[i],
                                              0.0 if term[i] else 1.0)
                    if done[i]:
                        seqs += self.adders[i].end_episode(map_obs(next_obs, itemgetter(i)),
                                                           row)
                        c.episodes += 1
                        self.history.train_returns.append((c.env_steps + n,
                                                           float(ep_return[i])))
                        ep_return[i] = 0.0
                        seeds[i] = self._episode_seed(i)
                    new += seqs
                c.sequences_added += len(new)
                if done.any():
                    next_obs, _ = self.envs.reset(seed=seeds, options={"reset_mask": done})
                obs = next_obs
                state = self.actor.reset_state(out.state, done)
                prev_steps = c.env_steps
                c.env_steps += n
                if remote is None:
                    for seq in new:
                        self.replay.add(seq)
                    self._learn()
                else:
                    self._learn_parallel(remote, new)
                bar.update(n)
                if c.env_steps // 100 > prev_steps // 100:
                    bar.set_postfix(self._progress_fields(), refresh=False)
                if cfg.eval_every and c.env_steps // cfg.eval_every > prev_steps // cfg.eval_every:
                    self.history.evals.append((c.env_steps, self.evaluate(cfg.eval_episodes)))
                    bar.set_postfix(self._progress_fields())
                if (self.checkpoint_path is not None and cfg.checkpoint_every
                        and c.env_steps // cfg.checkpoint_every
                        > prev_steps // cfg.checkpoint_every and due_since is None):
                    due_since = c.env_steps
                if due_since is not None and (
                        done.all() or c.env_steps - due_since >= cfg.checkpoint_every):
                    if remote is not None:
                        self._pull(remote)
                    self.save_checkpoint(self.checkpoint_path, exact=bool(done.all()))
                    due_since = None
                at_episode_ends = bool(done.all())
                if callback is not None:
                    callback(self)
            if remote is not None:
                self._pull(remote, catch_up=True)
        finally:
            if remote is not None:
                remote.close()
            torch.set_num_threads(threads)
            bar.close()
        if self.checkpoint_path is not None and at_episode_ends is not None:
            self.save_checkpoint(self.checkpoint_path, exact=at_episode_ends)
        return self.history

    def _progress_fields(self) -> dict[str, str]:
        """Progress-line fields: updates, updates per env step since learning started against
        the replay ratio's, and the last evaluation return."""
        c, cfg = self.counters, self.config
        per_step = cfg.replay_ratio / (cfg.batch_size * cfg.sequence_length)
        learning = max(1, c.env_steps - cfg.min_replay_size)
        fields = {"updates": str(c.learner_steps),
                  "upd/step": f"{c.learner_steps / learning:.2f}/{per_step:.2f}"}
        if self.history.evals:
            fields["eval_return"] = f"{self.history.evals[-1][1]:.1f}"
        return fields

    # ----------------------------------------------------------------------------- learning
    def _learn(self) -> None:
        c = self.counters
        due = updates_due(c.env_steps, self.config)
        if len(self.replay) == 0 or c.learner_steps >= due:
            return
        while c.learner_steps < due:
            batch = self.replay.sample(self.config.batch_size, self.rng)
            self.last_stats = self.learner.step(batch)
            c.learner_steps += 1
        self.actor.load_policy(self.learner.policy_state_dict())

    def _learn_parallel(self, remote: Any, sequences: list[dict[str, np.ndarray]]) -> None:
        """Sends the step's sequences, takes the newest weights, and waits while the learner
        lags the replay ratio by more than its tolerance (``baselines.mpo.parallel``)."""
        c = self.counters
        remote.insert(sequences, c.env_steps)
        weights = remote.poll()
        due = updates_due(c.env_steps, self.config)
        if remote.learner_steps < due - remote.tolerance:
            # Wait until every owed update is made, so that the actor then runs a whole
            # tolerance ahead again rather than waking at every update.
            remote.wait_for(due)
            weights = remote.poll() or weights
        if weights is not None:
            self.actor.load_policy(weights)
        c.learner_steps, self.last_stats = remote.learner_steps, remote.stats

    def _learner_state(self) -> dict[str, Any]:
        """What the learner process starts from (``parallel.LearnerProcess``)."""
        from baselines.mpo.parallel import replay_state

        return {"learner": self.learner.state_dict(),
                "replay": replay_state(self.replay) if len(self.replay) else None,
                "rng": self.rng.bit_generator.state, "torch_rng": torch.get_rng_state(),
                "learner_steps": self.counters.learner_steps,
                "env_steps": self.counters.env_steps}

    def _pull(self, remote: Any, catch_up: bool = False) -> None:
        """Copies the learner process's networks, replay and RNGs into this trainer."""
        from baselines.mpo.parallel import load_replay_state

        state = remote.pull(catch_up)
        self.learner.load_state_dict(state["learner"])
        self.actor.load_policy(self.learner.policy_state_dict())
        load_replay_state(self.replay, state["replay"])
        self.rng.bit_generator.state = state["rng"]
        torch.set_rng_state(state["torch_rng"])
        self.counters.learner_steps = int(state["learner_steps"])
        self.last_stats = state["stats"]

    # ----------------------------------------------------------------------------- checkpoints
    def state_dict(self, exact: bool = False) -> dict[str, Any]:
        """Plain types and tensors only (loadable with ``weights_only=True``)."""
        replay = None
        if self.config.checkpoint_replay:
            replay = self.replay.state_dict()
            replay["data"] = {k: torch.from_numpy(v) for k, v in replay["data"].items()}
        return {
            "format": CHECKPOINT_FORMAT,
            "exact": bool(exact),
            "config": json.dumps(self.config.to_dict()),
            "learner": self.learner.state_dict(),
            "replay": replay,
            "counters": dataclasses.asdict(self.counters),
            "history": dataclasses.asdict(self.history),
            "rng": self.rng.bit_generator.state,
            "torch_rng": torch.get_rng_state(),
            "actor_rng": self.actor.generator.get_state(),
        }

    def save_checkpoint(self, path: str | os.PathLike[str], exact: bool = False) -> None:
        """Writes the checkpoint atomically; ``exact``: every env just ended its episode."""
        save_atomic(self.state_dict(exact), path)

    def load_checkpoint(self, path: str | os.PathLike[str]) -> None:
        """Restores a checkpoint (``weights_only`` load); refuses one of another configuration."""
        try:
            state = torch.load(path, map_location="cpu", weights_only=True)
        except Exception as error:
            raise ValueError(f"{path}: not a readable MPO checkpoint ({error})") from error
        if not isinstance(state, dict) or state.get("format") != CHECKPOINT_FORMAT:
            found = state.get("format") if isinstance(state, dict) else type(state).__name__
            raise ValueError(f"{path}: checkpoint format {found!r}, expected "
                             f"{CHECKPOINT_FORMAT!r}; start a new checkpoint dir")
        changed = [d for d in config_differences(json.loads(state["config"]),
                                                 self.config.to_dict())
                   if d.split(":")[0] not in RESUMABLE_CONFIG_CHANGES]
        if changed:
            raise ValueError(f"{path} was made with another configuration ("
                             + "; ".join(changed) + "): resume with the same configuration or "
                             "use a new checkpoint dir")
        if not state["exact"]:
            warnings.warn(f"{path} was written mid-episode: the resumed run restarts every "
                          "environment, so it is not identical to an uninterrupted run "
                          "(see baselines.mpo.train)", RuntimeWarning, stacklevel=2)
        self.learner.load_state_dict(state["learner"])
        self.actor.load_policy(self.learner.policy_state_dict())
        if state["replay"] is not None:
            replay = dict(state["replay"])
            replay["data"] = {k: v.numpy() for k, v in replay["data"].items()}
            self.replay.load_state_dict(replay)
        self.counters = Counters(**state["counters"])
        self.history = History(
            evals=[tuple(e) for e in state["history"]["evals"]],
            train_returns=[tuple(e) for e in state["history"]["train_returns"]],
        )
        self.rng.bit_generator.state = state["rng"]
        torch.set_rng_state(state["torch_rng"])
        self.actor.generator.set_state(state["actor_rng"])
