"""Behaviour statistics of one recorded episode (paper Section 5, Table "Behaviour statistics";
Appendix "Behavior Statistics", Table "Additional behaviour statistics").

Every function takes a :class:`Recording` and returns a ``(2,)`` array: the value for the
home team and the away team. ``nan`` means undefined in this episode (e.g. no falls, no
passes). Per-timestep statistics average over the states after each control step (rows
``1..T-1``), as the paper averages "over environment steps episode-wise". Distances are
horizontal (x, y) between the player's root (pelvis) and the ball centre.
"""

from __future__ import annotations

import numpy as np

from baselines.analysis import events
from baselines.analysis.geometry import (
    ball_distances,
    goal_centre,
    grid_for,
    horizontal_speed,
)
from baselines.analysis.recording import Recording

CLOSE_DISTANCE = 2.0  # m, "within 2m of the ball"
SPREAD_DISTANCE = 5.0  # m, "at least 5m apart"
PASS_MIN_RANGE = 5.0  # m, pass frequency
LONG_PASS_RANGE = 10.0  # m, pass range / 10 m passes
EPISODE_SECONDS = 90.0  # "per 90s episode"

STEPS = slice(1, None)


def _per_team(rec: Recording, per_player: np.ndarray) -> np.ndarray:
    """Mean of a (T', n) per-player array over time and each team's players."""
    return np.array([np.mean(per_player[:, rec.players(k)]) for k in range(2)])


def _team_any(rec: Recording, flags: np.ndarray, at_least: int = 1) -> np.ndarray:
    """(2,) proportion of steps in which at least ``at_least`` team players have ``flags``."""
    return np.array([np.mean(flags[:, rec.players(k)].sum(1) >= at_least) for k in range(2)])


def _per_90(rec: Recording, counts: np.ndarray) -> np.ndarray:
    return np.asarray(counts, float) * EPISODE_SECONDS / rec.duration


def _ratio(num: np.ndarray, den: np.ndarray) -> np.ndarray:
    num, den = np.asarray(num, float), np.asarray(den, float)
    return np.divide(num, den, out=np.full_like(num, np.nan), where=den > 0)


# --- Basic -------------------------------------------------------------------------------------

def speed(rec: Recording) -> np.ndarray:
    """Speed: average absolute (horizontal) velocity of the team's players, m/s."""
    return _per_team(rec, horizontal_speed(rec.player_vel[STEPS]))


def getting_up(rec: Recording) -> np.ndarray:
    """Getting up: proportion of falls from which a player recovers before the episode ends.

    A fall starts when the env's fallen flag rises; it is recovered if the flag clears again
    within the same play segment. Falls cut short by a goal restart are censored (excluded).
    """
    fallen = np.asarray(rec.fallen, bool)
    seg = events.segments(rec)
    last_segment = seg[-1]
    recovered, total = np.zeros(2), np.zeros(2)
    for i in range(rec.n_players):
        team = rec.team[i]
        starts = np.flatnonzero(fallen[1:, i] & ~fallen[:-1, i]) + 1
        for t in starts:
            later = np.flatnonzero((seg[t:] == seg[t]) & ~fallen[t:, i])
            if later.size:
                recovered[team] += 1
                total[team] += 1
            elif seg[t] == last_segment:
                total[team] += 1
    return _ratio(recovered, total)


def upright(rec: Recording) -> np.ndarray:
    """Upright: proportion of timesteps in which the agent was not fallen (paper's fallen rule:
    a body part above the tibia touches the ground; upright after 10 steps not touching)."""
    return _per_team(rec, ~np.asarray(rec.fallen[STEPS], bool))


# --- Football ----------------------------------------------------------------------------------

def ball_control(rec: Recording) -> np.ndarray:
    """Ball control: proportion of timesteps in which the closest player to the ball is a
    member of the team."""
    closest = np.argmin(ball_distances(rec)[STEPS], axis=1)
    return np.array([np.mean(rec.team[closest] == k) for k in range(2)])


def possession(rec: Recording) -> np.ndarray:
    """Possession: proportion of timesteps the team possessed the ball, i.e. the last player to
    touch it (since the latest kickoff) is a member of the team."""
    last = np.asarray(rec.last_touch[STEPS], int)
    owner = np.where(last >= 0, rec.team[np.clip(last, 0, None)], -1)
    return np.array([np.mean(owner == k) for k in range(2)])


def ball_to_goal_velocity(rec: Recording) -> np.ndarray:
    """Ball-to-goal velocity: average velocity of the ball toward the centre of the goal the
    team attacks (horizontal projection on the unit vector from the ball to that goal), m/s
    (paper Sec. 7, Fig. "ablation" C: "the average velocity of the ball to the goal")."""
    ball = np.asarray(rec.ball_pos, np.float64)[STEPS, :2]
    vel = np.asarray(rec.ball_vel, np.float64)[STEPS, :2]
    out = np.zeros(2)
    for k in range(2):
        to_goal = goal_centre(float(rec.pitch[0, 0]), rec.attack_sign(k)) - ball
        unit = to_goal / np.maximum(np.linalg.norm(to_goal, axis=1, keepdims=True), 1e-9)
        out[k] = float(np.mean(np.einsum("td,td->t", unit, vel)))
    return out


def _touch_counts(rec: Recording) -> np.ndarray:
    counts = np.zeros(2)
    for touch in events.touches(rec):
        counts[touch.team] += 1
    return counts


def _pass_counts(rec: Recording, min_range: float) -> np.ndarray:
    return np.array([len(events.passes(rec, k, min_range)) for k in range(2)], float)


def pass_frequency(rec: Recording) -> np.ndarray:
    """Pass frequency: proportion of the team's ball touches which are passes of range 5m or
    more (a pass: consecutive touches by two teammates not separated by a goal; range: the
    straight-line distance the ball travels between the two touches)."""
    return _ratio(_pass_counts(rec, PASS_MIN_RANGE), _touch_counts(rec))


def pass_range(rec: Recording) -> np.ndarray:
    """Pass range: proportion of the team's passes (of any range) which are of range 10m or
    more."""
    return _ratio(_pass_counts(rec, LONG_PASS_RANGE), _pass_counts(rec, 0.0))


def passes_10m(rec: Recording) -> np.ndarray:
    """10m passes: number of passes of range 10m or greater per 90s episode."""
    return _per_90(rec, _pass_counts(rec, LONG_PASS_RANGE))


def close_to_ball(rec: Recording) -> np.ndarray:
    """Close to ball: proportion of timesteps in which at least one team player is within 2m of
    the ball."""
    return _team_any(rec, ball_distances(rec)[STEPS] <= CLOSE_DISTANCE)


def _interception_counts(rec: Recording) -> np.ndarray:
    return np.array([len(events.interceptions(rec, k)) for k in range(2)], float)


def net_interceptions(rec: Recording) -> np.ndarray:
    """Net interceptions: interceptions for minus interceptions against, per 90s episode. An
    interception is a touch by the team directly following a touch by an opponent (in the same
    play segment)."""
    won = _interception_counts(rec)
    return _per_90(rec, won - won[::-1])


def interceptions_by_opponent(rec: Recording) -> np.ndarray:
    """Interception by opponent: number of interceptions conceded to the opponent per 90s
    episode."""
    return _per_90(rec, _interception_counts(rec)[::-1])


# --- Team work ---------------------------------------------------------------------------------

def ball_crowding(rec: Recording) -> np.ndarray:
    """Ball crowding: proportion of timesteps in which both (with more than two per team: at
    least two) teammates are within 2m of the ball."""
    return _team_any(rec, ball_distances(rec)[STEPS] <= CLOSE_DISTANCE, at_least=2)


def division_of_labour(rec: Recording) -> np.ndarray:
    """Division of labour: DOL = 1 - E[1/T sum_t I_crowding] / E[1/T sum_t I_close-to-ball].

    Per episode this is 1 - ball crowding / close to ball; across episodes the report takes
    the ratio of the episode means, as the expectation in the paper's formula prescribes.
    """
    return 1.0 - _ratio(ball_crowding(rec), close_to_ball(rec))


def territory(rec: Recording, nx: int = 48) -> np.ndarray:
    """Territory: proportion of points on the pitch (cell centres of an ``nx``-wide grid) to
    which the closest player is a member of the team; ties count half to each team."""
    grid = grid_for(rec, 0, nx)
    points = grid.points
    pos = np.asarray(rec.player_pos[STEPS], np.float64)[:, :, :2]
    share = np.zeros(2)
    for step_pos in pos:
        dist = np.linalg.norm(points[None] - step_pos[:, None], axis=-1)  # (n, G)
        d0 = dist[rec.players(0)].min(0)
        d1 = dist[rec.players(1)].min(0)
        home = np.mean(d0 < d1) + 0.5 * np.mean(d0 == d1)
        share += [home, 1.0 - home]
    return share / len(pos)


def teammates_spread_out(rec: Recording) -> np.ndarray:
    """Teammates spread-out: proportion of timesteps in which the teammates are at least 5m
    apart (with more than two per team: every pair)."""
    pos = np.asarray(rec.player_pos[STEPS], np.float64)[:, :, :2]
    out = np.zeros(2)
    for k in range(2):
        team_pos = pos[:, rec.players(k)]
        gaps = np.linalg.norm(team_pos[:, :, None] - team_pos[:, None], axis=-1)
        iu = np.triu_indices(rec.team_size, 1)
        out[k] = np.mean(gaps[:, iu[0], iu[1]].min(1) >= SPREAD_DISTANCE) if iu[0].size else np.nan
    return out
