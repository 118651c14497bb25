"""Many matches over worker processes: ``MatchBatch`` without the GIL between cores.

``MatchProcesses`` has ``MatchBatch``'s interface (``run``, ``seed``, the result arrays,
``infos``) for the vector envs (``FootballSelfPlayVectorEnv(num_processes=K)``): the N matches
are split into K contiguous chunks, each stepped by a ``MatchBatch`` in its own worker
process, started by ``forkserver`` by default (as Stable-Baselines3's ``SubprocVecEnv``:
safe beside torch's threads; a script then needs the ``if __name__ == "__main__":`` guard).
Actions, reset / step masks and every result array live in one shared-memory block, so a
step sends each worker one short message and copies nothing through pipes. Match i is the
same ``FootballGame`` with the same generator as in ``MatchBatch``, so the trajectories are
identical (``tests/football_env/test_processes.py``).

Why: the Python of a match step (rewards, observations, events) holds the GIL, and threads
stepping other matches wait for it between their physics calls; processes do not share a
GIL (``benchmarks/env_speed.py`` measures both). The price is a start-up of a few seconds
per worker (imports and compilation) and one copy of the model per process.
"""

from __future__ import annotations

import multiprocessing as mp
import traceback
from collections.abc import Sequence
from multiprocessing.shared_memory import SharedMemory
from typing import Any

import numpy as np

from football_env.game import FootballGame
from football_env.vector import BatchResults, ChunkRunner, MatchBatch, result_specs

_ALIGN = 64
_INPUTS = ("actions", "reset", "step")  # written by the parent, read by the workers


def _layout(template: FootballGame, n: int) -> dict[str, tuple[tuple[int, ...], str, int]]:
    """{name: (shape, dtype, byte offset)} of the shared block for ``n`` matches: the result
    arrays (``vector.result_specs``), then the inputs (actions, reset and step masks)."""
    p, a = template.scene.num_players, template.scene.num_actuators
    specs = {name: (shape, dtype) for name, (shape, dtype, _) in
             result_specs(n, p, template.observations.build()).items()}
    specs.update(zip(_INPUTS, (((n, p, a), np.float64), ((n,), np.bool_), ((n,), np.bool_))))
    layout, offset = {}, 0
    for name, (shape, dtype) in specs.items():
        layout[name] = (shape, np.dtype(dtype).str, offset)
        size = int(np.prod(shape)) * np.dtype(dtype).itemsize
        offset += -(-size // _ALIGN) * _ALIGN
    return layout


def _results(arrays: dict[str, Any]) -> dict[str, Any]:
    """The result arrays of the shared block's views (everything but the inputs)."""
    return {k: v for k, v in arrays.items() if k not in _INPUTS}


def _views(buffer: Any, layout: dict[str, tuple[tuple[int, ...], str, int]]
           ) -> dict[str, np.ndarray]:
    return {name: np.ndarray(shape, dtype, buffer=buffer, offset=offset)
            for name, (shape, dtype, offset) in layout.items()}


def _block_size(layout: dict[str, tuple[tuple[int, ...], str, int]]) -> int:
    shape, dtype, offset = max(layout.values(), key=lambda v: v[2])
    return offset + int(np.prod(shape)) * np.dtype(dtype).itemsize


def _serve(conn: Any, shm_name: str, layout: dict, rows: tuple[int, int],
           num_threads: int, game_kwargs: dict[str, Any]) -> None:
    """A worker: a ``MatchBatch`` of matches ``rows`` writing its results into the block."""
    shm = SharedMemory(name=shm_name)
    shared = batch = None
    try:
        start, stop = rows
        shared = {k: v[start:stop] for k, v in _views(shm.buf, layout).items()}
        batch = MatchBatch(stop - start, num_threads, **game_kwargs)
        batch.set_results(_results(shared))
        conn.send(("ready", None))
        while True:
            command, argument = conn.recv()
            if command == "close":
                break
            try:
                if command == "run":
                    batch.run(shared["reset"], shared["step"], shared["actions"], argument)
                elif command == "seed":
                    batch.seed(argument)
                conn.send(("ok", None))
            except Exception:  # reported to the parent, which raises it
                conn.send(("error", traceback.format_exc()))
        batch.close()
    finally:
        del shared, batch
        try:
            shm.close()
        except BufferError:  # views still alive at exit: the OS frees the mapping
            pass


class MatchProcesses(BatchResults):
    """N matches of one configuration, stepped in ``num_processes`` worker processes.

    Args:
      num_matches: N.
      num_processes: worker processes (at most N), each stepping a contiguous chunk.
      num_threads: threads per worker (default 1: the processes use the cores).
      start_method: ``multiprocessing`` start method of the workers.
      **game_kwargs: ``FootballGame`` keywords (picklable, for the workers).

    The result arrays are those of ``MatchBatch``, views of the shared block.
    """

    def __init__(self, num_matches: int, num_processes: int, num_threads: int | None = None,
                 start_method: str = "forkserver", **game_kwargs: Any):
        if not isinstance(num_matches, (int, np.integer)) or num_matches < 1:
            raise ValueError(f"num_matches must be a positive integer, got {num_matches!r}")
        if not isinstance(num_processes, (int, np.integer)) or num_processes < 1:
            raise ValueError(f"num_processes must be a positive integer, got {num_processes!r}")
        self.num_matches = n = int(num_matches)
        template = FootballGame(**game_kwargs)
        self.games = [template]  # not stepped: spaces and player teams only
        self.team_size = template.team_size
        self.num_players = template.scene.num_players
        self.num_actuators = template.scene.num_actuators
        self.observation_keys: tuple[str, ...] = tuple(template.observations.space().spaces)
        layout = _layout(template, n)
        self._shm: SharedMemory | None = SharedMemory(create=True, size=_block_size(layout))
        self._arrays = _views(self._shm.buf, layout)
        specs = result_specs(n, self.num_players, {})  # initial values (obs start at zero)
        for name, (_, _, fill) in specs.items():
            self._arrays[name][:] = fill
        self.set_results(_results(self._arrays))
        self.chunks = ChunkRunner(n, min(int(num_processes), n)).chunks
        context = mp.get_context(start_method)
        self._conns, self._workers = [], []
        try:
            for chunk in self.chunks:
                parent, child = context.Pipe()
                worker = context.Process(
                    target=_serve, daemon=True, name="football-matches",
                    args=(child, self._shm.name, layout, (int(chunk[0]), int(chunk[-1]) + 1),
                          1 if num_threads is None else int(num_threads), game_kwargs))
                worker.start()
                child.close()
                self._conns.append(parent)
                self._workers.append(worker)
            self._collect()
        except BaseException:
            self.close()
            raise

    def _died(self, c: int) -> str:
        return f"worker {c} died (exit code {self._workers[c].exitcode})"

    def _command(self, messages: Sequence[tuple[str, Any]]) -> None:
        """Sends worker c ``messages[c]``, then waits for every reply; raises the first
        worker error (a traceback, or which worker died)."""
        errors = []
        for c, (conn, message) in enumerate(zip(self._conns, messages)):
            try:
                conn.send(message)
            except (BrokenPipeError, OSError):
                errors.append(self._died(c))
        self._collect(errors)

    def _collect(self, errors: list[str] | None = None) -> None:
        errors = list(errors or ())
        for c, conn in enumerate(self._conns):
            try:
                status, detail = conn.recv()
            except (EOFError, OSError):
                status, detail = "error", self._died(c)
            if status == "error" and detail not in errors:
                errors.append(detail)
        if errors:
            raise RuntimeError("a match worker process failed:\n" + errors[0])

    def seed(self, seeds: Sequence[int | None]) -> None:
        """Match i's generator becomes ``default_rng(seeds[i])`` where not None."""
        seeds = list(seeds)
        self._command([("seed", [seeds[j] for j in chunk]) for chunk in self.chunks])

    def run(self, reset: np.ndarray, step: np.ndarray, actions: np.ndarray | None,
            placement: dict | None = None) -> None:
        """``MatchBatch.run`` across the workers."""
        a = self._arrays
        a["reset"][:] = reset
        a["step"][:] = step
        if actions is not None:
            a["actions"][:] = actions
        self._command([("run", placement)] * len(self._conns))

    def close(self) -> None:
        for conn in self._conns:
            try:
                conn.send(("close", None))
            except (BrokenPipeError, OSError):
                pass
        for worker in self._workers:
            worker.join(timeout=10)
            if worker.is_alive():
                worker.kill()
        for conn in self._conns:
            conn.close()
        self._conns, self._workers = [], []
        if self._shm is not None:
            self.set_results(dict.fromkeys(_results(self._arrays)))
            self._arrays, self.obs = {}, {}  # no views left on the block
            try:
                self._shm.close()
            except BufferError:  # a caller still holds a view: unlinking frees it later
                pass
            self._shm.unlink()
            self._shm = None
