"""Many matches in one process, stepped in parallel by native threads.

``MatchBatch`` holds N independent football matches that share one compilation: the
scene is composed and compiled once, and every other match runs on a replica of it
(``Scene.replica``: its own ``MjData``; one ``MjModel`` copy per worker thread, shared
by that thread's matches, each match writing its own pitch back before it simulates).
A control step of the batch runs each worker thread over its chunk of matches; a
thread performs whole control steps (``FootballGame.step``: the substeps with their
goal and touch checks, then the observations), so every match follows exactly the
trajectory of a single env with the same seed. ``mj_step1`` / ``mj_step2`` release
the GIL, so the physics of different matches runs on different cores while the
Python of one match overlaps the physics of others. (``mujoco.rollout`` also steps
many ``MjData`` in native threads, but as open-loop ``mj_step`` sequences returning
states and sensors: it cannot check goals and touches (contacts) after every
substep, so it would change the game; ``benchmarks/env_speed.py`` measures both.)
The Python of a match step (rewards, observations, events: about a tenth of it) holds
the GIL, and threads stepping other matches wait for it between their physics calls;
``num_processes=K`` runs the same ``MatchBatch`` code in K worker processes over shared
memory instead (``football_env.processes``), which shares no GIL between cores.

Two APIs sit on it, both with Gymnasium 1.x autoreset (``AutoresetMode``, default
``NEXT_STEP``: the step after an episode ends resets that match, ignores its action
and returns its first observation, reward 0 and its reset infos):

* ``FootballVectorEnv``: a ``gymnasium.vector.VectorEnv`` of ``HumanoidFootball-v0``
  (``gym.make_vec("HumanoidFootball-v0", num_envs=N)``), the other players acting
  uniformly at random from generators seeded as the single env seeds them.
* ``FootballSelfPlayVectorEnv``: every player acts; arrays are laid out
  ``(num_envs, num_agents, ...)`` (``possible_agents`` order, home first), the
  batch-then-agent layout of TorchRL's multi-agent tensordicts and of MARL actor
  loops, so a policy network sees ``obs.reshape(num_envs * num_agents, ...)`` as
  one batch and one team is ``[:, :team_size]``. Episodes end for all players of a
  match at once, so ``terminated`` / ``truncated`` are ``(num_envs,)``.

``reset(seed=s)`` seeds match i with ``s + i`` (as Gymnasium's vector envs do); match
i then reproduces ``HumanoidFootball-v0`` / ``football_env.parallel_env()`` reset with
seed ``s + i`` exactly (``tests/football_env/test_vector.py``). Infos follow the
single env's table (``docs/observations.md``), batched: every key an array with the
match (and, for per-agent keys in the self-play form, agent) as leading axes.

An actor loop::

    envs = FootballSelfPlayVectorEnv(num_envs=16, walker_version="2019")
    obs, infos = envs.reset(seed=0)
    for _ in range(steps):
        flat = {k: v.reshape(-1, *v.shape[2:]) for k, v in obs.items()}
        actions = policy(flat).reshape(envs.num_envs, envs.num_agents, -1)
        obs, rewards, terminated, truncated, infos = envs.step(actions)
        # a match whose episode ended restarts on the next step (NEXT_STEP):
        # store (obs_t, a_t, r_t, done_t) transitions except those of that restart step
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from typing import TYPE_CHECKING, Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space

from football_env.arrays import MatchArrays
from football_env.events import balls_within_reach, end_steps
from football_env.game import GOAL_RANGE, FootballGame, check_placement, finite_or_zero
from football_env.parallel_env import FootballParallelEnv, agent_names
from football_env.rewards import CHANNELS, channel_key
from football_env.scenarios import with_scenario
from football_env.scene import near_goal
from football_env.validation import check_actions, check_seed

if TYPE_CHECKING:
    from football_env.processes import MatchProcesses


def default_num_threads(walker: str | None = None) -> int:
    """The cores this process may run on; one for BoxHead walkers, whose physics is too
    cheap for threads to pay (4 BoxHead 1v1 matches: 2152 control steps/s on one thread,
    1331 on two, 2 cores; humanoids gain 1.9x)."""
    if walker == "boxhead":
        return 1
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


class ChunkRunner:
    """Runs ``fn(indices)`` over fixed contiguous chunks of ``range(n)`` in parallel:
    chunk 0 on the calling thread, the others on a pool of native threads. Chunk c is
    always the same set of indices (its items may share one ``MjModel``). ``walker`` picks
    the default thread count (``default_num_threads``)."""

    def __init__(self, n: int, num_threads: int | None = None, walker: str | None = None):
        threads = default_num_threads(walker) if num_threads is None else int(num_threads)
        if threads < 1:
            raise ValueError(f"num_threads must be >= 1, got {num_threads!r}")
        self.chunks = [c for c in np.array_split(np.arange(n), min(threads, n)) if c.size]
        self._pool = (ThreadPoolExecutor(len(self.chunks) - 1, thread_name_prefix="match")
                      if len(self.chunks) > 1 else None)

    @property
    def num_threads(self) -> int:
        return len(self.chunks)

    def run(self, fn: Callable[[np.ndarray], None]) -> None:
        futures = [self._pool.submit(fn, c) for c in self.chunks[1:]] if self._pool else []
        try:
            fn(self.chunks[0])
        finally:
            for future in futures:
                future.result()

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown()
            self._pool = None


def replicate(template, n: int, chunks: Sequence[np.ndarray], replica: Callable) -> list:
    """``n`` items for ``ChunkRunner`` chunks: ``template`` is item 0; the first item of
    every other chunk is ``replica(template, False)`` (its own model copy) and the rest
    of a chunk ``replica(first, True)`` (sharing the chunk's model)."""
    items: list = [None] * n
    for c, chunk in enumerate(chunks):
        first = template if c == 0 else replica(template, False)
        items[chunk[0]] = first
        for j in chunk[1:]:
            items[j] = replica(first, True)
    return items


def seed_list(seed: int | Sequence[int | None] | None, n: int) -> list[int | None]:
    """Gymnasium's vector seeding: ``None`` for all, ``s`` as ``s, s + 1, ...``, or one per env
    (each None or a non-negative integer, ``validation.check_seed``)."""
    accepted = f"None, a non-negative integer or a list of {n} of them"
    if seed is None:
        return [None] * n
    if isinstance(seed, (int, np.integer)) and not isinstance(seed, (bool, np.bool_)):
        return [check_seed(seed) + i for i in range(n)]
    if isinstance(seed, (str, bytes, bool, np.bool_)) or not isinstance(seed, (Sequence,
                                                                            np.ndarray)):
        raise TypeError(f"seed must be {accepted}, got {seed!r}")
    seeds = list(seed)
    if len(seeds) != n:
        raise ValueError(f"seed must be {accepted}, got a list of {len(seeds)}")
    return [check_seed(s, f"seed[{i}]") for i, s in enumerate(seeds)]


def reset_mask(options: dict | None, n: int) -> tuple[np.ndarray, dict | None]:
    """The ``options["reset_mask"]`` of Gymnasium 1.x vector resets (all by default)."""
    if not options or "reset_mask" not in options:
        return np.ones(n, dtype=bool), options
    options = dict(options)
    mask = options.pop("reset_mask")
    if not isinstance(mask, np.ndarray) or mask.shape != (n,) or mask.dtype != np.bool_:
        raise ValueError(f"options['reset_mask'] must be a bool array of shape ({n},)")
    if not mask.any():
        raise ValueError("options['reset_mask'] must select at least one env")
    return mask, options or None


#: The reward channels of the infos (keys ``rewards.channel_key(name)``), in
#: ``MatchBatch.channels`` order.
INFO_CHANNELS = tuple(CHANNELS)
#: Their info keys ``reward_<name>``, in the same order.
INFO_CHANNEL_KEYS = tuple(channel_key(c) for c in INFO_CHANNELS)


def result_specs(n: int, num_players: int, sample: dict[str, np.ndarray]
                 ) -> dict[str, tuple[tuple[int, ...], Any, Any]]:
    """{name: (shape, dtype, initial value)} of a batch's result arrays for ``n`` matches:
    ``obs/<key>`` per observation key (``sample``: one match's observations), then the
    fields ``MatchBatch`` documents."""
    p = num_players
    specs: dict[str, tuple[tuple[int, ...], Any, Any]] = {
        f"obs/{k}": ((n, *v.shape), np.float32, 0) for k, v in sample.items()}
    specs.update({
        "channels": ((n, len(INFO_CHANNELS), p), np.float64, 0),
        "goal": ((n,), np.int64, 0), "scorer": ((n,), np.int64, -1),
        "possessor": ((n,), np.int64, -1), "touch": ((n, p), np.bool_, False),
        "fallen": ((n, p), np.bool_, False), "unstable": ((n,), np.bool_, False),
        "terminated": ((n,), np.bool_, False), "truncated": ((n,), np.bool_, False),
        "score": ((n, 2), np.int64, 0)})
    return specs


class BatchResults:
    """The result arrays of a batch (``MatchBatch``, and
    ``football_env.processes.MatchProcesses``) and their batched views; needs ``games[0]``."""

    def set_results(self, arrays: dict[str, np.ndarray]) -> None:
        """Binds the arrays named as in ``result_specs``: ``obs`` and the other fields."""
        self.obs = {k[4:]: v for k, v in arrays.items() if k.startswith("obs/")}
        for name, value in arrays.items():
            if not name.startswith("obs/"):
                setattr(self, name, value)

    def team(self) -> np.ndarray:
        """(P,) team code of each player: 0 home, 1 away."""
        return self.games[0].scene.player_team

    def game_reward(self) -> np.ndarray:
        """(N, P) the env reward: scoring + conceding."""
        idx = [INFO_CHANNELS.index("scoring"), INFO_CHANNELS.index("conceding")]
        return self.channels[:, idx[0]] + self.channels[:, idx[1]]

    def infos(self) -> dict[str, np.ndarray]:
        """The single env's info keys for every match and player, batched: per-match
        keys (N, ...), per-player keys (N, P), among them one ``reward_<name>`` key (N, P)
        per reward channel."""
        team = self.team()
        channels = self.channels.copy()
        possession = np.where(self.possessor >= 0, team[np.maximum(self.possessor, 0)], -1)
        return {
            "score": self.score.copy(),
            "physics_unstable": self.unstable.copy(),
            "touched_ball": self.touch.copy(),
            "fallen": self.fallen.copy(),
            "touches": self.touch.copy(),
            "possession": possession,
            "goal_team": np.select([self.goal > 0, self.goal < 0], [0, 1], -1),
            "goal_scorer": self.scorer.copy(),
            "match_result": channels[:, INFO_CHANNELS.index("match_result")].astype(np.int64),
            **{key: channels[:, k] for k, key in enumerate(INFO_CHANNEL_KEYS)},
        }


class MatchBatch(BatchResults):
    """N football matches of one configuration, stepped together by ``ChunkRunner``.

    Args:
      num_matches: N.
      num_threads: worker threads (default: ``default_num_threads(walker)``).
      **game_kwargs: ``FootballGame`` keywords.

    After ``run`` the arrays below hold, per match, the latest step (or reset):
    ``obs[key]`` (N, P, ...) float32; ``channels`` (N, C, P) float64 in ``INFO_CHANNELS``
    order; ``goal`` (N,) +1 / -1 / 0;
    ``scorer`` (N,); ``possessor`` (N,) last toucher (the scorer on a goal step), -1
    none; ``touch``, ``fallen`` (N, P) bool; ``unstable``, ``terminated``,
    ``truncated`` (N,) bool; ``score`` (N, 2) int64.
    """

    def __init__(self, num_matches: int, num_threads: int | None = None, **game_kwargs: Any):
        if not isinstance(num_matches, (int, np.integer)) or num_matches < 1:
            raise ValueError(f"num_matches must be a positive integer, got {num_matches!r}")
        self.num_matches = n = int(num_matches)
        self.runner = ChunkRunner(n, num_threads, game_kwargs.get("walker"))
        template = FootballGame(**game_kwargs)
        self.games: list[FootballGame] = replicate(
            template, n, self.runner.chunks, lambda g, share: g.replica(share))
        scene = template.scene
        self._builder, self._rewards = template.observations, template.rewards
        self.team_size = template.team_size
        self.num_players = p = scene.num_players
        self.num_actuators = scene.num_actuators
        sample = template.observations.build()
        #: In the single env's order (its ``spaces.Dict`` sorts them), which flattening follows.
        self.observation_keys: tuple[str, ...] = tuple(template.observations.space().spaces)
        self.set_results({name: np.full(shape, fill, dtype) for name, (shape, dtype, fill)
                          in result_specs(n, p, sample).items()})
        self.rngs = [np.random.default_rng() for _ in range(n)]
        self._actions = np.zeros((n, p, self.num_actuators))
        self._reset = np.zeros(n, bool)
        self._step = np.zeros(n, bool)
        # Per match, from its state after the latest run (read by the next step's physics):
        # a player within touch range of the ball, the ball near a goal.
        self._ball_near = np.ones(n, bool)
        self._near_goal = np.ones(n, bool)
        self._placement: dict | None = None

    def seed(self, seeds: Sequence[int | None]) -> None:
        """Match i's generator becomes ``default_rng(seeds[i])`` where not None
        (``FootballParallelEnv.reset(seed=...)``)."""
        for i, s in enumerate(seeds):
            if s is not None:
                self.rngs[i] = np.random.default_rng(s)

    def run(self, reset: np.ndarray, step: np.ndarray, actions: np.ndarray | None,
            placement: dict | None = None) -> None:
        """Resets the matches where ``reset`` (kick-offs placed by ``placement``, checked by
        ``check_placement``), steps those where ``step`` with their rows of ``actions``
        (N, P, A) (validated and clipped: ``check_actions``), in parallel."""
        if placement:  # every match's placement checked before any match changes
            for j in np.flatnonzero(reset):
                self.games[j].check_reset(self.rngs[j], placement)
        self._placement = placement
        self._reset[:] = reset
        self._step[:] = step & ~self._reset
        if actions is not None:
            self._actions[:] = actions
        self.runner.run(self._work)

    def _work(self, chunk: np.ndarray) -> None:
        """One step of a thread's matches: resets and physics match by match, then the
        fallen flags (``events.end_steps``), the rewards and the observations of the
        chunk's matches in one batched pass each, from one gathering of their arrays
        (``MatchArrays``; gathered again only for the matches a goal has sent back to
        kick-off since). The observation pass also reads, for the next step's physics,
        which matches have the ball within a player's reach or near a goal."""
        stepped, results = [], []
        for j in chunk:
            game = self.games[j]
            if self._reset[j]:
                game.reset(self.rngs[j], self._placement)
                self._record_reset(j)
            elif self._step[j]:
                stepped.append(j)
                results.append(game.simulate(self._actions[j], bool(self._ball_near[j]),
                                             bool(self._near_goal[j]), finish_contacts=False))
        if stepped:
            end_steps([self.games[j].contacts for j in stepped])
        observed = chunk[self._reset[chunk] | self._step[chunk]]
        if not observed.size:
            return
        arrays = MatchArrays.of([self.games[j].scene.data for j in observed])
        fresh = []
        if stepped:
            rows = np.searchsorted(observed, stepped)
            kicked = self._conclude(np.asarray(stepped), results, arrays.take(rows))
            fresh = [j for j, k in zip(stepped, kicked) if k]
        if fresh and len(observed) > 1:
            arrays.update(np.searchsorted(observed, fresh),
                          MatchArrays.of([self.games[j].scene.data for j in fresh]))
        self._observe(observed, arrays)

    def _record_reset(self, j: int) -> None:
        self.channels[j] = 0.0
        self.goal[j], self.scorer[j], self.possessor[j] = 0, -1, -1
        self.touch[j] = self.fallen[j] = False
        self.unstable[j] = self.terminated[j] = self.truncated[j] = False
        self.score[j] = 0

    def _conclude(self, stepped: np.ndarray, results: list[tuple[int, bool]],
                  arrays: MatchArrays) -> list[bool]:
        """Rewards of the matches just simulated (``FootballGame.simulate``) from their
        ``arrays``, then their outcomes (``FootballGame.conclude``); whether each kicked
        off again (after a goal)."""
        games = [self.games[j] for j in stepped]
        channels = self._rewards.compute_batch(
            arrays, np.array([r[0] for r in results]), np.array([g.last_touch for g in games]),
            np.array([g.ends(*r) for g, r in zip(games, results)]),
            np.stack([g.goals for g in games]), [g.rewards.geometry() for g in games])
        self.channels[stepped] = np.stack([channels[c] for c in INFO_CHANNELS], axis=1)
        restarted = []
        for i, (j, game, (goal_j, unstable_j)) in enumerate(zip(stepped, games, results)):
            o = game.conclude(goal_j, unstable_j, {c: v[i] for c, v in channels.items()})
            restarted.append(o.restarts_play)
            self.goal[j], self.scorer[j] = o.goal, o.scorer
            self.possessor[j] = o.scorer if o.goal else game.last_touch
            self.touch[j], self.fallen[j] = o.touch, o.fallen
            self.unstable[j], self.terminated[j], self.truncated[j] = (
                o.unstable, o.terminated, o.truncated)
            self.score[j] = game.goals
        return restarted

    def _observe(self, rows: np.ndarray, arrays: MatchArrays) -> None:
        """Observations of matches ``rows`` (their current ``arrays``) in one batched pass
        (``FootballGame.observe``), and, from the same arrays, the ``simulate`` hints of
        their next step (ball within a player's reach, ball near a goal)."""
        games = [self.games[j] for j in rows]
        s = self.games[0].scene
        ball = arrays.geom_xpos[:, s.ball_geom]
        self._ball_near[rows] = balls_within_reach(arrays.xpos[:, s.root_body], ball)
        self._near_goal[rows] = near_goal(ball[:, 0], np.array([g.scene.pitch.half_length
                                                                  for g in games]), GOAL_RANGE)
        obs = self._builder.build_batch(
            arrays, np.stack([g.observations.prev_action for g in games]),
            [g.observations.arena_points() for g in games])
        unstable = np.array([g.unstable for g in games])
        for key, value in obs.items():
            if unstable.any():
                value[unstable] = finite_or_zero(value[unstable])
            self.obs[key][rows] = value

    def close(self) -> None:
        self.runner.close()


#: Info keys with one value per player (the others are per match).
PLAYER_INFO_KEYS = ("touched_ball", "fallen", "match_result", *INFO_CHANNEL_KEYS)


class _Autoreset:
    """Gymnasium 1.x autoreset bookkeeping shared by the two football APIs."""

    def _init_autoreset(self, n: int, mode: AutoresetMode | str) -> None:
        self.autoreset_mode = AutoresetMode(mode)
        self._needs_reset = np.zeros(n, bool)
        self._started = False

    def _begin_step(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        """(reset, step) masks of this step's matches."""
        if not self._started:
            raise RuntimeError("step() called before reset()")
        if self.autoreset_mode == AutoresetMode.NEXT_STEP:
            return self._needs_reset.copy(), ~self._needs_reset
        if self.autoreset_mode == AutoresetMode.DISABLED and self._needs_reset.any():
            raise RuntimeError(
                f"envs {np.flatnonzero(self._needs_reset).tolist()} ended; with autoreset "
                "disabled reset them with reset(options={'reset_mask': mask}) first")
        return np.zeros(n, bool), np.ones(n, bool)


class FootballSelfPlayVectorEnv(_Autoreset):
    """N football matches, every player acting: arrays (num_envs, num_agents, ...).

    Args:
      num_envs: matches.
      num_threads: worker threads (default: ``default_num_threads(walker)``; with
        ``num_processes`` > 1, threads per process, default 1).
      num_processes: worker processes (default 1: the matches are stepped by threads of
        this process). K > 1 steps them in K spawned processes sharing memory with this one
        (``football_env.processes``): no GIL shared between cores, the same trajectories.
      autoreset_mode: Gymnasium ``AutoresetMode`` (default ``NEXT_STEP``; ``SAME_STEP``
        puts the ended episodes' last observations and infos in ``infos["final_obs"]``
        / ``infos["final_info"]`` with the ``_final_obs`` mask).
      scenario, **env_kwargs: as ``football_env.parallel_env`` (no rendering).

    ``reset(seed, options)``: ``options`` may hold ``reset_mask`` (Gymnasium's) and the
    kick-off placement of ``FootballParallelEnv.reset`` (the same for every match reset,
    as ``SyncVectorEnv`` passes it to each sub-env). A rejected seed or placement raises
    before any match changes (with ``num_processes`` > 1, before any match of a process
    changes: a placement that fits some matches' pitches and not others' may leave other
    processes' matches reset).
    ``step(actions)``: actions (num_envs, num_agents, 56) in [-1, 1]. Returns
    observations {key: (num_envs, num_agents, ...)} float32 (or (num_envs, num_agents,
    size) with ``flatten_observations``), rewards (num_envs, num_agents) float64 (the
    game reward), terminated and truncated (num_envs,) bool, and infos: per-player keys
    (``touched_ball``, ``fallen``, ``match_result``, and ``reward_<name>`` (num_envs,
    num_agents) per reward channel) and per-match keys (``score`` (num_envs, 2),
    ``touches`` (num_envs, num_agents), ``physics_unstable``, ``possession``,
    ``goal_team``, ``goal_scorer``).
    """

    def __init__(self, num_envs: int, num_threads: int | None = None,
                 autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
                 scenario: str = "football", num_processes: int = 1, **env_kwargs: Any):
        kwargs = with_scenario(scenario, env_kwargs)
        if kwargs.pop("render_mode", None) is not None:
            raise ValueError("the vector envs do not render; render a single env instead")
        for key in ("render_width", "render_height"):
            kwargs.pop(key, None)
        self.flatten_observations = bool(kwargs.pop("flatten_observations", False))
        if num_processes == 1:
            self.batch: MatchBatch | MatchProcesses = MatchBatch(num_envs, num_threads,
                                                                 **kwargs)
        else:
            from football_env.processes import MatchProcesses

            self.batch = MatchProcesses(num_envs, num_processes, num_threads, **kwargs)
        self.num_envs = self.batch.num_matches
        self.num_agents = self.batch.num_players
        self.possible_agents = agent_names(self.batch.team_size)
        self.observation_keys = self.batch.observation_keys
        self._init_autoreset(self.num_envs, autoreset_mode)
        self.closed = False

    # ------------------------------------------------------------------- API
    def reset(self, *, seed: int | Sequence[int | None] | None = None,
              options: dict | None = None) -> tuple[Any, dict[str, Any]]:
        n = self.num_envs
        mask, placement = self._reset_options(options)
        seeds = [s if m else None for s, m in zip(seed_list(seed, n), mask)]
        if placement and isinstance(self.batch, MatchBatch):  # rejected before any change
            for j in np.flatnonzero(mask):
                rng = self.batch.rngs[j] if seeds[j] is None else np.random.default_rng(seeds[j])
                self.batch.games[j].check_reset(rng, placement)
        self._seed(seeds)
        self.batch.run(mask, np.zeros(n, bool), None, placement)
        self._needs_reset[mask] = False
        self._started = True
        return self._observations(), self._infos(mask)

    def _seed(self, seeds: list[int | None]) -> None:
        """Seeds the matches about to reset (None: keep their generator going)."""
        self.batch.seed(seeds)

    def _reset_options(self, options: dict | None) -> tuple[np.ndarray, dict | None]:
        """(reset mask, checked kick-off placement), validated before anything changes."""
        mask, rest = reset_mask(options, self.num_envs)
        return mask, check_placement(rest, self.num_agents) if rest else None

    def step(self, actions) -> tuple[Any, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        b = self.batch
        joint = check_actions(actions, (self.num_envs, self.num_agents, b.num_actuators))
        resetting, stepping = self._begin_step(self.num_envs)
        b.run(resetting, stepping, joint)
        return self._finish_step(resetting)

    def _finish_step(self, resetting: np.ndarray):
        b = self.batch
        rewards = b.game_reward()
        terminated, truncated = b.terminated.copy(), b.truncated.copy()
        observations, infos = self._observations(), self._infos()
        ended = terminated | truncated
        if self.autoreset_mode == AutoresetMode.SAME_STEP and ended.any():
            infos = self._same_step_reset(ended, observations, infos)
            observations = self._observations()
        self._needs_reset = ended
        return observations, rewards, terminated, truncated, infos

    def _same_step_reset(self, ended, observations, infos) -> dict[str, Any]:
        final_obs = np.full(self.num_envs, None, dtype=object)
        for j in np.flatnonzero(ended):
            final_obs[j] = _take(observations, j)
        final = {"final_obs": final_obs, "_final_obs": ended.copy(),
                 "final_info": infos, "_final_info": ended.copy()}
        self.batch.run(ended, np.zeros(self.num_envs, bool), None)
        fresh = self._infos()
        return {**_where(ended, fresh, infos), **final}

    # -------------------------------------------------------------- batches
    def _observations(self) -> Any:
        obs = self.batch.obs
        if self.flatten_observations:
            n, p = self.num_envs, self.num_agents
            return np.concatenate([obs[k].reshape(n, p, -1) for k in self.observation_keys],
                                  axis=2)
        return {k: v.copy() for k, v in obs.items()}

    def _infos(self, mask: np.ndarray | None = None) -> dict[str, Any]:
        """Infos of every match (``mask``: the matches just reset; the others keep theirs)."""
        return self.batch.infos()

    def close(self) -> None:
        if not self.closed:
            self.batch.close()
            self.closed = True

    def __del__(self):
        try:
            self.close()
        except Exception:  # interpreter shutdown
            pass


def _take(tree: Any, j: int) -> Any:
    """Row j of a batched dict / array."""
    if isinstance(tree, dict):
        return {k: _take(v, j) for k, v in tree.items()}
    return tree[j]


def _where(mask: np.ndarray, a: Any, b: Any) -> Any:
    """Rows of ``a`` where ``mask``, else of ``b`` (matching trees of batched arrays)."""
    if isinstance(a, dict):
        return {k: _where(mask, a[k], b[k]) for k in a}
    m = mask.reshape(mask.shape + (1,) * (np.ndim(a) - 1))
    return np.where(m, a, b)


def _zeros(tree: Any) -> Any:
    if isinstance(tree, dict):
        return {k: _zeros(v) for k, v in tree.items()}
    return np.zeros_like(tree)


def _with_masks(infos: dict[str, Any], mask: np.ndarray) -> dict[str, Any]:
    """Gymnasium's vector info layout: every key beside a ``_key`` bool mask."""
    out: dict[str, Any] = {}
    for key, value in infos.items():
        out[key] = _with_masks(value, mask) if isinstance(value, dict) else value
        out[f"_{key}"] = mask.copy()
    return out


class FootballVectorEnv(FootballSelfPlayVectorEnv, gym.vector.VectorEnv):
    """``HumanoidFootball-v0`` as a Gymnasium ``VectorEnv``: N matches, one controlled player
    each (``agent``), the others acting uniformly at random (the single env's default).

    Observation, action spaces and infos are those of the single env batched along a
    first axis (infos in Gymnasium's vector layout, each key with its ``_key`` mask).
    Keywords as ``FootballSelfPlayVectorEnv`` plus ``agent`` (default ``home_0``).
    ``max_episode_steps`` (passed by ``gym.make_vec``) is not supported: use ``time_limit``.
    """

    def __init__(self, num_envs: int, agent: str = "home_0", num_threads: int | None = None,
                 autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
                 scenario: str = "football", max_episode_steps: int | None = None,
                 num_processes: int = 1, **env_kwargs: Any):
        if max_episode_steps is not None:
            raise ValueError("max_episode_steps is not supported; use time_limit (seconds)")
        super().__init__(num_envs, num_threads, autoreset_mode, scenario, num_processes,
                         **env_kwargs)
        if agent not in self.possible_agents:
            raise ValueError(f"unknown agent {agent!r}; agents are {self.possible_agents}")
        self.agent = agent
        self._index = self.possible_agents.index(agent)
        self._others = [i for i in range(self.num_agents) if i != self._index]
        self._policy_rngs = [np.random.default_rng() for _ in range(self.num_envs)]
        self.metadata = {"autoreset_mode": self.autoreset_mode,
                         "render_modes": [], "render_fps": FootballParallelEnv.metadata[
                             "render_fps"]}
        self.render_mode = None
        template = self.batch.games[0]
        dict_space = template.observations.space()
        if self.flatten_observations:  # as FootballParallelEnv flattens it
            boxes = [dict_space[k] for k in self.observation_keys]
            self.single_observation_space = spaces.Box(
                np.concatenate([b.low.ravel() for b in boxes]),
                np.concatenate([b.high.ravel() for b in boxes]), dtype=np.float32)
        else:
            self.single_observation_space = dict_space
        self.single_action_space = spaces.Box(-1.0, 1.0, (self.batch.num_actuators,),
                                              np.float32)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)

    def _seed(self, seeds: list[int | None]) -> None:
        super()._seed(seeds)
        for j, s in enumerate(seeds):
            if s is not None:  # FootballSingleAgentEnv.reset: the others' policies use s + 1
                self._policy_rngs[j] = np.random.default_rng(s + 1)

    def step(self, actions):
        b = self.batch
        n, a = self.num_envs, b.num_actuators
        mine = check_actions(actions, (n, a))
        resetting, stepping = self._begin_step(n)
        joint = np.empty((n, self.num_agents, a))
        joint[:, self._index] = mine
        for j in np.flatnonzero(stepping):  # the single env draws them in agent order
            joint[j, self._others] = self._policy_rngs[j].uniform(-1.0, 1.0,
                                                                  (len(self._others), a))
        b.run(resetting, stepping, joint)
        observations, rewards, terminated, truncated, infos = self._finish_step(resetting)
        return observations, rewards[:, self._index], terminated, truncated, infos

    def _same_step_reset(self, ended, observations, infos) -> dict[str, Any]:
        out = super()._same_step_reset(ended, observations, infos)
        final = _take_rows(out["final_info"], ended)
        out["final_info"] = _with_masks(_where(ended, final, _zeros(final)), ended)
        return out

    def _observations(self) -> Any:
        obs = self.batch.obs
        i = self._index
        if self.flatten_observations:
            return np.concatenate([obs[k][:, i].reshape(self.num_envs, -1)
                                   for k in self.observation_keys], axis=1)
        return {k: obs[k][:, i].copy() for k in self.observation_keys}

    def _infos(self, mask: np.ndarray | None = None) -> dict[str, Any]:
        """Gymnasium's layout; after a masked reset only the reset envs' entries, as
        ``SyncVectorEnv`` gives them (the others zero, their ``_key`` masks False)."""
        infos = self.batch.infos()
        i = self._index
        for key in PLAYER_INFO_KEYS:
            infos[key] = infos[key][:, i]
        if mask is None or mask.all():
            return _with_masks(infos, np.ones(self.num_envs, bool))
        return _with_masks(_where(mask, infos, _zeros(infos)), mask)


def _take_rows(infos: dict[str, Any], mask: np.ndarray) -> dict[str, Any]:
    """Drops the mask keys of a vector info dict (they are rebuilt for ``mask``)."""
    return {k: (_take_rows(v, mask) if isinstance(v, dict) else v)
            for k, v in infos.items() if not k.startswith("_")}


class ThreadedSyncVectorEnv(gym.vector.SyncVectorEnv):
    """Gymnasium's ``SyncVectorEnv`` over ``envs`` whose steps and resets run on
    ``ChunkRunner`` threads (chunk c: the envs that may share chunk c's model, see
    ``replicate``); outcomes and infos are exactly ``SyncVectorEnv``'s.

    For envs whose per-env Python is small next to their physics (the drills: one
    player, drill-specific infos); football batches its infos in ``MatchBatch``.
    """

    def __init__(self, envs: Sequence[gym.Env], runner: ChunkRunner,
                 autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP):
        super().__init__([lambda e=e: e for e in envs], copy=True,
                         autoreset_mode=AutoresetMode(autoreset_mode))
        self.runner = runner

    def reset(self, *, seed: int | Sequence[int | None] | None = None,
              options: dict | None = None):
        n = self.num_envs
        seeds = seed_list(seed, n)
        mask, options = reset_mask(options, n)
        self._terminations[mask] = False
        self._truncations[mask] = False
        self._autoreset_envs[mask] = False
        results: list = [None] * n

        def work(chunk: np.ndarray) -> None:
            for i in chunk:
                if mask[i]:
                    results[i] = self.envs[i].reset(seed=seeds[i], options=options)

        self.runner.run(work)
        infos: dict[str, Any] = {}
        for i in np.flatnonzero(mask):
            self._env_obs[i], info = results[i]
            infos = self._add_info(infos, info, i)
        self._observations = gym.vector.utils.concatenate(
            self.single_observation_space, self._env_obs, self._observations)
        return self._copy(self._observations), infos

    def step(self, actions):
        n, mode = self.num_envs, self.autoreset_mode
        actions = list(gym.vector.utils.iterate(self.action_space, actions))
        if mode == AutoresetMode.DISABLED and self._autoreset_envs.any():
            raise RuntimeError(
                f"envs {np.flatnonzero(self._autoreset_envs).tolist()} ended; with autoreset "
                "disabled reset them with reset(options={'reset_mask': mask}) first")
        results: list = [None] * n
        finals: list = [None] * n

        def work(chunk: np.ndarray) -> None:
            for i in chunk:
                env = self.envs[i]
                if mode == AutoresetMode.NEXT_STEP and self._autoreset_envs[i]:
                    obs, info = env.reset()
                    results[i] = (obs, 0.0, False, False, info)
                    continue
                obs, reward, terminated, truncated, info = env.step(actions[i])
                if mode == AutoresetMode.SAME_STEP and (terminated or truncated):
                    finals[i] = {"final_obs": obs, "final_info": info}
                    obs, info = env.reset()
                results[i] = (obs, reward, terminated, truncated, info)

        self.runner.run(work)
        infos: dict[str, Any] = {}
        for i in range(n):
            (self._env_obs[i], self._rewards[i], self._terminations[i],
             self._truncations[i], info) = results[i]
            if finals[i] is not None:
                infos = self._add_info(infos, finals[i], i)
            infos = self._add_info(infos, info, i)
        self._observations = gym.vector.utils.concatenate(
            self.single_observation_space, self._env_obs, self._observations)
        self._autoreset_envs = np.logical_or(self._terminations, self._truncations)
        return (self._copy(self._observations), np.copy(self._rewards),
                np.copy(self._terminations), np.copy(self._truncations), infos)

    def _copy(self, observations):
        from copy import deepcopy

        return deepcopy(observations) if self.copy else observations

    def close_extras(self, **kwargs: Any) -> None:
        self.runner.close()
        super().close_extras(**kwargs)
