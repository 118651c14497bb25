"""Acting and learning in parallel: Acme's actor / replay / learner shape on one machine.

``MPOConfig.parallel`` makes :meth:`baselines.mpo.Trainer.train` run the learner and the replay
in a learner process (``multiprocessing`` with ``spawn``) while the training loop's process keeps
the environments and the actor (a copy of the policy)::

    training loop (envs -> Actor -> SequenceAdder)  --- sequences + env steps --->  learner process
    Actor.load_policy  <--- policy weights every ``weights_period`` updates ---  (replay, Learner)

Rate limiter (Acme's ``SampleToInsertRatio`` with its error buffer): the learner runs an update
only while one is owed (``train.updates_due`` of the env steps inserted so far), so it never
samples more than ``replay_ratio`` transitions per env step; the actor waits whenever the
learner is more than :func:`tolerance_updates` updates behind. At the end of ``train`` the
learner catches up, so a parallel run makes exactly as many updates as the synchronous loop
(not the same ones: the actor acts with weights up to ``weights_period`` + tolerance updates
old, and what is sampled when depends on timing, so parallel runs are not bit-reproducible;
the synchronous loop stays the exact, seeded option).

Messages travel through two ``multiprocessing`` queues (their feeder threads never block a put,
so neither side can deadlock on a full pipe), few of them: the training loop sends env steps
with the sequences they bring (one message per ``sequence_period`` steps, and before it waits
or pulls state), the learner sends its update count with the weights (every
``weights_period`` updates and whenever it has made every update owed); learner and replay
state go as ``torch.save`` bytes read back with ``weights_only=True``. The learner process
ignores SIGINT (the training loop handles Ctrl-C and stops it), exits when its parent is gone,
and reports an exception as its traceback, re-raised in the training loop as ``RuntimeError``.
Scripts that train in parallel need the usual ``if __name__ == "__main__":`` guard of
``spawn``; the learner process starts with ``OMP_WAIT_POLICY=PASSIVE`` (:func:`passive_openmp`).
"""

from __future__ import annotations

import contextlib
import io
import os
import queue
import signal
import traceback
from collections.abc import Iterator, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
import torch

from baselines.mpo.config import MPOConfig
from baselines.mpo.learner import Learner
from baselines.mpo.priors import PriorPolicy
from baselines.mpo.replay import Batch, SequenceReplay

#: Seconds between liveness checks while one side waits for the other.
POLL_SECONDS = 1.0
#: Seconds ``close`` waits for the learner process to exit before terminating it.
JOIN_SECONDS = 10.0


def available_cores() -> int:
    """CPU cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # Not Linux.
        return os.cpu_count() or 1


def learner_threads(config: MPOConfig, parallel: bool | None = None) -> int:
    """Torch threads for learning: ``config.learner_threads`` if set, else every core but the
    actor's in the learner process (``parallel``) and half the cores in the synchronous loop
    (the actor and the environments' threads need the rest), at most 4 either way: these
    networks' matrices are small, and threads that wait for a busy core cost far more than
    they give (on 2 shared cores under load, the synchronous smoke run took 41 s with one
    thread and over 300 s with two)."""
    if config.learner_threads is not None:
        return max(1, int(config.learner_threads))
    parallel = config.parallel if parallel is None else parallel
    cores = available_cores()
    return max(1, min(4, cores - 1 if parallel else cores // 2))


@contextlib.contextmanager
def passive_openmp() -> Iterator[None]:
    """``OMP_WAIT_POLICY=PASSIVE`` (unless the caller set it) for processes started inside:
    OpenMP threads that spin at every barrier while another process (the actor, the other
    jobs of a shared machine) holds their core cost far more than they give (two torch
    threads on 2 busy cores: 0.80 s per update spinning, 0.13 s passive, 0.09 s with one
    thread). libgomp reads it when torch loads, so it is set for the spawned child only."""
    unset = "OMP_WAIT_POLICY" not in os.environ
    if unset:
        os.environ["OMP_WAIT_POLICY"] = "PASSIVE"
    try:
        yield
    finally:
        if unset:
            os.environ.pop("OMP_WAIT_POLICY", None)


def tolerance_updates(config: MPOConfig) -> int:
    """Updates the learner may lag the replay ratio before the actor waits (Acme's error buffer
    ``min_replay_size * tolerance * samples_per_insert``, in updates; at least one)."""
    per_update = config.batch_size * config.sequence_length
    return max(1, int(config.replay_tolerance * config.min_replay_size * config.replay_ratio
                      / per_update))


def to_bytes(obj: Any) -> bytes:
    buffer = io.BytesIO()
    torch.save(obj, buffer)
    return buffer.getvalue()


def from_bytes(data: bytes) -> Any:
    return torch.load(io.BytesIO(data), map_location="cpu", weights_only=True)


def replay_state(replay: SequenceReplay) -> dict[str, Any]:
    """``replay.state_dict()`` with tensors (``torch.save`` / ``weights_only`` friendly)."""
    state = replay.state_dict()
    state["data"] = {k: torch.from_numpy(np.ascontiguousarray(v))
                     for k, v in state["data"].items()}
    return state


def load_replay_state(replay: SequenceReplay, state: dict[str, Any]) -> None:
    state = dict(state)
    state["data"] = {k: v.numpy() for k, v in state["data"].items()}
    replay.load_state_dict(state)


class LearnerProcess:
    """The training loop's handle on the learner process (see the module docstring).

    ``state``: ``to_bytes`` of a dict with ``learner`` (``Learner.state_dict``), ``replay``
    (:func:`replay_state` or None), ``rng`` (the replay-sampling generator's state),
    ``torch_rng``, ``learner_steps`` and ``env_steps``; :meth:`pull` returns the same dict.
    """

    def __init__(self, observation_space: gym.Space, action_space: gym.spaces.Box,
                 config: MPOConfig, priors: Sequence[PriorPolicy], state: bytes) -> None:
        import multiprocessing

        ctx = multiprocessing.get_context("spawn")
        self.config = config
        self.tolerance = tolerance_updates(config)
        start = from_bytes(state)
        self.learner_steps = int(start["learner_steps"])
        self._pending: list[Batch] = []
        self._env_steps = self._sent_steps = int(start["env_steps"])
        self.stats: dict[str, float] = {}
        self._inbox, self._outbox = ctx.Queue(), ctx.Queue()
        self.process = ctx.Process(
            target=_serve, name="mpo-learner", daemon=True,
            args=(observation_space, action_space, config, list(priors), state, self._inbox,
                  self._outbox, os.getpid()))
        with passive_openmp():
            self.process.start()
        self._weights: dict[str, torch.Tensor] | None = None

    # ---------------------------------------------------------------- messages
    def insert(self, sequences: list[Batch], env_steps: int) -> None:
        """New replay sequences and the env step count they bring the run to. Steps that bring
        no sequence are only counted here and travel with the next message (a sequence, a wait,
        a pull): one message per ``sequence_period`` env steps, not one per step."""
        self._pending += sequences
        self._env_steps = int(env_steps)
        if self._pending:
            self._flush()

    def _flush(self) -> None:
        if self._pending or self._env_steps > self._sent_steps:
            self._inbox.put(("insert", self._pending, self._env_steps))
            self._pending, self._sent_steps = [], self._env_steps

    def _handle(self, message: tuple[Any, ...]) -> Any:
        kind = message[0]
        if kind == "error":
            self.close()
            raise RuntimeError(f"the MPO learner process failed:\n{message[1]}")
        if kind == "weights":
            self.learner_steps, weights, self.stats = message[1], message[2], message[3]
            self._weights = {k: torch.from_numpy(v) for k, v in weights.items()}
        return message

    def _get(self) -> tuple[Any, ...]:
        while True:
            try:
                return self._handle(self._outbox.get(timeout=POLL_SECONDS))
            except queue.Empty:
                if not self.process.is_alive():
                    raise RuntimeError(f"the MPO learner process died (exit code "
                                       f"{self.process.exitcode})") from None

    def poll(self) -> dict[str, torch.Tensor] | None:
        """Reads what arrived without waiting; returns the newest policy weights, if any."""
        while True:
            try:
                self._handle(self._outbox.get_nowait())
            except queue.Empty:
                break
        weights, self._weights = self._weights, None
        return weights

    def wait_for(self, learner_steps: int) -> None:
        """Blocks until the learner has made ``learner_steps`` updates (the rate limiter)."""
        self._flush()
        while self.learner_steps < learner_steps:
            self._get()

    def pull(self, catch_up: bool = False) -> dict[str, Any]:
        """The learner's state now (after every insert sent so far); with ``catch_up`` after
        it has made every update owed."""
        self._flush()
        self._inbox.put(("state", catch_up))
        while True:
            message = self._get()
            if message[0] == "state":
                state = from_bytes(message[1])
                self.learner_steps = int(state["learner_steps"])
                self.stats = state["stats"]
                return state

    def close(self) -> None:
        """Stops the learner process (terminated if it does not exit within JOIN_SECONDS)."""
        if self.process.is_alive():
            try:
                self._inbox.put(("stop",))
            except (OSError, ValueError):
                pass
            self.process.join(JOIN_SECONDS)
        if self.process.is_alive():
            self.process.terminate()
            self.process.join(JOIN_SECONDS)
        for q in (self._inbox, self._outbox):
            q.cancel_join_thread()
            q.close()


def _serve(observation_space: gym.Space, action_space: gym.spaces.Box, config: MPOConfig,
           priors: list[PriorPolicy], state: bytes, inbox: Any, outbox: Any,
           parent: int) -> None:
    """The learner process: replay inserts, rate-limited updates, weights out."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        _learn_forever(observation_space, action_space, config, priors, state, inbox, outbox,
                       parent)
    except Exception:  # Reported to the training loop, which raises it.
        outbox.put(("error", traceback.format_exc()))
    finally:
        outbox.close()
        outbox.join_thread()


def _learn_forever(observation_space: gym.Space, action_space: gym.spaces.Box,
                   config: MPOConfig, priors: list[PriorPolicy], state_bytes: bytes,
                   inbox: Any, outbox: Any, parent: int) -> None:
    from baselines.mpo.train import updates_due

    torch.set_num_threads(learner_threads(config))
    state = from_bytes(state_bytes)
    learner = Learner(observation_space, action_space, config, priors)
    learner.load_state_dict(state["learner"])
    replay = SequenceReplay(config.replay_capacity)
    if state["replay"] is not None:
        load_replay_state(replay, state["replay"])
    rng = np.random.default_rng()
    rng.bit_generator.state = state["rng"]
    torch.set_rng_state(state["torch_rng"])
    steps, env_steps = int(state["learner_steps"]), int(state["env_steps"])
    stats: dict[str, float] = {}

    def update() -> None:
        # The training loop hears of updates only through these messages: every
        # weights_period updates and whenever every update owed so far is made (what a
        # waiting actor waits for), not after every update.
        nonlocal steps, stats
        stats = learner.step(replay.sample(config.batch_size, rng))
        steps += 1
        if steps % config.weights_period == 0 or steps == updates_due(env_steps, config):
            weights = {k: v.numpy() for k, v in learner.policy_state_dict().items()}
            outbox.put(("weights", steps, weights, stats))

    while True:
        owed = len(replay) > 0 and steps < updates_due(env_steps, config)
        try:
            message = inbox.get_nowait() if owed else inbox.get(timeout=POLL_SECONDS)
        except queue.Empty:
            if os.getppid() != parent:  # The training loop is gone.
                return
            if owed:
                update()
            continue
        kind = message[0]
        if kind == "insert":
            for seq in message[1]:
                replay.add(seq)
            env_steps = message[2]
        elif kind == "state":
            while message[1] and len(replay) > 0 and steps < updates_due(env_steps, config):
                update()
            outbox.put(("state", to_bytes({
                "learner": learner.state_dict(), "replay": replay_state(replay),
                "rng": rng.bit_generator.state, "torch_rng": torch.get_rng_state(),
                "learner_steps": steps, "env_steps": env_steps, "stats": stats})))
        elif kind == "stop":
            return
        else:
            raise ValueError(f"unknown message {kind!r} (expected insert, state or stop)")
