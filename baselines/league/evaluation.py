"""Evaluation series: a player against an opponent over many matches, with intervals.

The paper evaluates agents in 90 s matches against held-out opponents (Sec. 4.2, appendix
"Evaluation Agents"). :func:`evaluate` plays ``player`` (a team spec of
:func:`baselines.league.evaluators.evaluator_team`: ``random``, a scripted bot, a shipped
team, an exported policy file, or a comma-separated line-up) against ``opponent`` once per
seed, the player at home on even match indices and away on odd ones, and
:func:`summarise` reports from the player's side:

* goal difference per match with a 95 % Student-t interval over the matches;
* wins / draws / losses (the sign of the goal difference) and the goals;
* the **stall share**: the share of the match in which a player of the team and the ball
  are both still (horizontal speeds below ``STILL_SPEED`` = 0.2 m/s, about 4 % of a
  BoxHead's top speed) in a stretch lasting at least ``STILL_SECONDS`` = 1 s (shorter
  pauses are turns and restarts, not stalls), averaged over the team's players, with its
  95 % interval (clipped to [0, 1]); the mean longest stall and the mean longest stretch
  of the ball lying still (s);
* the time of the first goal (either side; median over the matches that had one).

Seeds: match ``k`` resets the env with ``seeds[k]``; the player's policies are seeded
``2 * seeds[k]`` and the opponent's ``2 * seeds[k] + 1``, so a match does not depend on the
others or on ``jobs`` (the worker processes a series is split over).
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from baselines.league.match import play_match

#: Horizontal speed (m/s) below which a player or the ball counts as still.
STILL_SPEED = 0.2
#: Shortest stretch (s) of a player and the ball both still that counts as a stall.
STILL_SECONDS = 1.0
#: First seed of the default evaluation seeds (far from the training seeds 0, 1, 2, ...).
EVALUATION_SEED = 10_000


@dataclass
class MatchRecord:
    """One match from the player's side."""

    seed: int
    home: bool
    goals_for: int
    goals_against: int
    seconds: float
    stall_share: float
    longest_stall: float  # seconds, the longest over the team's players
    longest_ball_still: float  # seconds, the longest stretch of the ball lying still
    first_goal: float | None  # seconds into the match, either side; None without goals
    unstable: bool  # the physics blew up and truncated the match
    extra: dict[str, float] = field(default_factory=dict)

    @property
    def goal_diff(self) -> int:
        return self.goals_for - self.goals_against


class StallMeter:
    """Step observer (``play_match(observers=...)``) marking the steps in which each player
    of ``players`` (indices into ``possible_agents``) and the ball are both still."""

    def __init__(self, env: Any, players: Sequence[int]) -> None:
        self.env, self.players = env, list(players)
        self.still: list[np.ndarray] = []
        self.ball_still: list[bool] = []
        self.first_goal: float | None = None
        self.unstable = False

    def __call__(self, observations: Mapping[str, Any], rewards: Mapping[str, float],
                 terminations: Mapping[str, bool], truncations: Mapping[str, bool],
                 infos: Mapping[str, Any]) -> None:
        state = self.env.match_state()
        ball = float(np.hypot(*np.asarray(state["ball_vel"])[:2]))
        speed = np.hypot(*np.asarray(state["player_vel"])[self.players, :2].T)
        self.still.append((speed < STILL_SPEED) & (ball < STILL_SPEED))
        self.ball_still.append(ball < STILL_SPEED)
        info = next(iter(infos.values()))
        if self.first_goal is None and int(info["goal_team"]) >= 0:
            self.first_goal = float(state["time"])
        self.unstable |= bool(info["physics_unstable"])

    def stalls(self, control_timestep: float) -> tuple[float, float, float]:
        """(stall share averaged over the players, longest stall, longest stretch of the
        ball lying still; seconds)."""
        if not self.still:
            return 0.0, 0.0, 0.0
        still = np.asarray(self.still)  # (steps, players)
        shortest = max(1, int(round(STILL_SECONDS / control_timestep)))
        shares, longest = [], 0
        for column in still.T:
            runs = _run_lengths(column)
            shares.append(sum(r for r in runs if r >= shortest) / len(column))
            longest = max([longest, *runs])
        ball = max([0, *_run_lengths(np.asarray(self.ball_still))])
        return float(np.mean(shares)), longest * control_timestep, ball * control_timestep


def _run_lengths(flags: np.ndarray) -> list[int]:
    """Lengths of the runs of True in a boolean vector."""
    padded = np.concatenate([[False], np.asarray(flags, bool), [False]])
    edges = np.flatnonzero(np.diff(padded.astype(np.int8)))
    return (edges[1::2] - edges[::2]).tolist()


#: ``after_match(env, side) -> {name: value}``: more per-match figures (e.g. from a
#: recording wrapper), ``side`` 0 home / 1 away being the player's.
AfterMatch = Callable[[Any, int], Mapping[str, float]]


def make_env(team_size: int = 1, walker: str = "boxhead", seconds: float = 90.0) -> Any:
    """The evaluation env: a ParallelEnv with Dict observations, matches of ``seconds``."""
    import football_env

    return football_env.parallel_env(team_size=team_size, walker=walker, time_limit=seconds)


def play_series(player: str, opponent: str, seeds: Sequence[int], env: Any,
                after_match: AfterMatch | None = None) -> list[MatchRecord]:
    """``player`` against ``opponent`` in ``env``, one match per seed, sides alternating by
    the seed's index in the whole series (even: the player at home); ``seeds`` items may be
    ``(index, seed)`` pairs so a split series keeps its sides."""
    from baselines.league.evaluators import evaluator_team
    from baselines.league.match import team_players

    records = []
    agents = list(env.possible_agents)
    for k, seed in (s if isinstance(s, tuple) else (i, s) for i, s in enumerate(seeds)):
        home = k % 2 == 0
        side = 0 if home else 1
        ours = evaluator_team(player, env, seed=2 * seed)
        theirs = evaluator_team(opponent, env, seed=2 * seed + 1)
        meter = StallMeter(env, [agents.index(p) for p in team_players(env, side)])
        out = play_match(env, *((ours, theirs) if home else (theirs, ours)), seed=seed,
                         observers=[meter])
        share, longest, ball_still = meter.stalls(env.control_timestep)
        extra = dict(after_match(env, side)) if after_match is not None else {}
        records.append(MatchRecord(int(seed), home, out.score[side], out.score[1 - side],
                                   out.steps * env.control_timestep, share, longest,
                                   ball_still, meter.first_goal, meter.unstable, extra))
    return records


def _play_chunk(player: str, opponent: str, seeds: list[tuple[int, int]], team_size: int,
                walker: str, seconds: float) -> list[MatchRecord]:
    torch = sys.modules.get("torch")  # policy files act in NumPy; torch only if loaded
    if torch is not None:
        torch.set_num_threads(1)  # one thread per process
    env = make_env(team_size, walker, seconds)
    try:
        return play_series(player, opponent, seeds, env)
    finally:
        env.close()


def evaluate(player: str, opponent: str, matches: int = 200, seconds: float = 90.0,
             first_seed: int = EVALUATION_SEED, team_size: int = 1, walker: str = "boxhead",
             jobs: int = 1) -> list[MatchRecord]:
    """``matches`` matches of ``player`` against ``opponent`` on seeds ``first_seed``,
    ``first_seed + 1``, ..., in ``jobs`` processes (the same records for any ``jobs``)."""
    if matches < 1:
        raise ValueError(f"matches must be at least 1, got {matches}")
    if jobs < 1:
        raise ValueError(f"jobs must be at least 1, got {jobs}")
    seeds = [(k, first_seed + k) for k in range(matches)]
    if jobs == 1:
        env = make_env(team_size, walker, seconds)
        try:
            return play_series(player, opponent, seeds, env)
        finally:
            env.close()
    chunks = [seeds[j::jobs] for j in range(jobs)]
    with ProcessPoolExecutor(max_workers=jobs) as pool:
        parts = list(pool.map(_play_chunk, *zip(*[(player, opponent, c, team_size, walker,
                                                   seconds) for c in chunks], strict=True)))
    order = {seed: k for k, seed in seeds}
    return sorted((r for part in parts for r in part), key=lambda r: order[r.seed])


def t_interval(values: Sequence[float]) -> tuple[float, float, float]:
    """(mean, low, high): the mean with its 95 % Student-t interval (NaN bounds for fewer
    than two values)."""
    from scipy import stats

    x = np.asarray(values, float)
    mean = float(x.mean())
    if len(x) < 2:
        return mean, float("nan"), float("nan")
    half = float(stats.t.ppf(0.975, len(x) - 1) * x.std(ddof=1) / np.sqrt(len(x)))
    return mean, mean - half, mean + half


def summarise(records: Sequence[MatchRecord]) -> dict[str, Any]:
    """Series figures from the player's side (see the module docs)."""
    if not records:
        raise ValueError("no matches to summarise")
    d = np.array([r.goal_diff for r in records], float)
    mean, low, high = t_interval(d)
    stall, stall_low, stall_high = t_interval([r.stall_share for r in records])
    first = [r.first_goal for r in records if r.first_goal is not None]
    out: dict[str, Any] = {
        "matches": len(records), "seconds": float(np.mean([r.seconds for r in records])),
        "goal_diff": mean, "ci95_low": low, "ci95_high": high,
        "wins": int(np.sum(d > 0)), "draws": int(np.sum(d == 0)), "losses": int(np.sum(d < 0)),
        "goals_for": int(sum(r.goals_for for r in records)),
        "goals_against": int(sum(r.goals_against for r in records)),
        "goalless": int(sum(r.goals_for + r.goals_against == 0 for r in records)),
        "stall_share": stall, "stall_ci95_low": max(0.0, stall_low),
        "stall_ci95_high": min(1.0, stall_high),
        "longest_stall_s": float(np.mean([r.longest_stall for r in records])),
        "longest_ball_still_s": float(np.mean([r.longest_ball_still for r in records])),
        "first_goal_median_s": float(np.median(first)) if first else None,
        "unstable": int(sum(r.unstable for r in records)),
    }
    for key in sorted({k for r in records for k in r.extra}):
        out[key] = float(np.nanmean([r.extra.get(key, np.nan) for r in records]))
    return out


def records_as_dicts(records: Sequence[MatchRecord]) -> list[dict[str, Any]]:
    return [asdict(r) for r in records]
