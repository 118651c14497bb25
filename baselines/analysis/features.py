"""Binary game features and decision-tree labels of recorded states (paper Section 6.1 and
appendix "Knowledge Representation", Table "acc:knowledge_fea").

Every feature is computed for each recorded state (row ``t``) from the perspective of each
player ``i``: ``game_features(rec)[name]`` is a (T, n) bool array. "Home" is the goal the
player's team defends, "away" the goal it attacks (the paper's table uses the same words from
the agent's side). "Teammate" and "opponent" features hold when *any* teammate / opponent
has the property (exact for the paper's 2v2). Distances are horizontal (x, y).

Event features (dribbling, intercepting, passing, shooting) follow ``events``: they are set
on the rows of a touch (from its first to its last contact step) and are defined by the
touch's consequence, as the paper describes them ("kicking with different consequences"):

* dribbling: the player's touch is followed, in the same play segment, by its own next touch;
* X intercepting the ball: X's touch follows a touch by the other team;
* passing (>= d m): the player's touch is the first of a pass (``events.passes``) of range
  >= d;
* shooting: the player's touch is the last before a goal for its team
  (``events.scoring_touches``).

All 39 rows of the table are implemented (``FEATURES``); the paper's text counts 44
features but its table lists these 39. The mutually exclusive labels
(``decision_tree_labels``) reconstruct the hierarchy of the paper's Figure 10A from its
text: fallen players first, then the player's own kicks, then who is closest to the ball
and in which half the ball is.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from baselines.analysis import events
from baselines.analysis.recording import Recording

#: "Close to" threshold (m) of the table's "(<= 2m)" features.
CLOSE = 2.0
#: Pass ranges (m) of the table's passing features.
PASS_RANGES = (5.0, 10.0, 15.0)


@dataclass(frozen=True)
class Feature:
    name: str
    title: str  # as in the paper's table


def _feature_list() -> tuple[Feature, ...]:
    f = [Feature("ball_close_to_away_goal", "Ball close to away goal (<= 2m)"),
         Feature("ball_close_to_home_goal", "Ball close to home goal (<= 2m)"),
         Feature("ball_in_away_half", "Ball in away half"),
         Feature("ball_in_home_half", "Ball in home half"),
         Feature("agent_on_ground", "Agent on the ground"),
         Feature("agent_in_away_half", "Agent in away half"),
         Feature("agent_in_home_half", "Agent in home half"),
         Feature("dribbling", "Dribbling"),
         Feature("agent_intercepting", "Agent intercepting the ball"),
         Feature("teammate_intercepting", "Teammate intercepting the ball"),
         Feature("opponent_intercepting", "Opponent intercepting the ball")]
    f += [Feature(f"passing_{d:g}m", f"Passing (>= {d:g}m)") for d in PASS_RANGES]
    f.append(Feature("shooting", "Shooting"))
    for who in ("agent", "teammate", "opponent"):
        w = who.capitalize()
        f += [Feature(f"{who}_close_to_away_goal", f"{w} close to away goal (<= 2m)"),
              Feature(f"{who}_close_to_home_goal", f"{w} close to home goal (<= 2m)"),
              Feature(f"{who}_close_to_ball", f"{w} close to ball (<= 2m)"),
              Feature(f"{who}_closest_to_away_goal", f"{w} closest to away goal"),
              Feature(f"{who}_closest_to_home_goal", f"{w} closest to home goal"),
              Feature(f"{who}_closest_to_ball", f"{w} closest to ball")]
    for who in ("teammate", "opponent"):
        w = who.capitalize()
        f += [Feature(f"{who}_on_ground", f"{w} on the ground"),
              Feature(f"{who}_in_home_half", f"{w} in home half"),
              Feature(f"{who}_in_away_half", f"{w} in away half")]
    return tuple(f)


#: The game features of the paper's table, in its order.
FEATURES: tuple[Feature, ...] = _feature_list()
FEATURE_NAMES = tuple(f.name for f in FEATURES)


def _touch_features(rec: Recording) -> dict[str, np.ndarray]:
    """(T, n) event features of the toucher (the player's own kicks)."""
    t, n = rec.n_steps, rec.n_players
    out = {name: np.zeros((t, n), bool) for name in
           ("dribbling", "intercepting", "shooting", *[f"passing_{d:g}m" for d in PASS_RANGES])}
    touches = events.touches(rec)
    for a, b in zip(touches[:-1], touches[1:], strict=True):
        if a.segment != b.segment:
            continue
        if a.player == b.player:
            out["dribbling"][a.start:a.end + 1, a.player] = True
        if a.team != b.team:
            out["intercepting"][b.start:b.end + 1, b.player] = True
    for tr in events.passes(rec):
        for d in PASS_RANGES:
            if tr.range >= d:
                out[f"passing_{d:g}m"][tr.first.start:tr.first.end + 1, tr.first.player] = True
    for touch in events.scoring_touches(rec):
        out["shooting"][touch.start:touch.end + 1, touch.player] = True
    return out


def game_features(rec: Recording) -> dict[str, np.ndarray]:
    """Every feature of ``FEATURES`` as a (T, n) bool array (row t, perspective player i)."""
    n = rec.n_players
    team = rec.team
    sign = np.where(team == 0, 1.0, -1.0)  # attack direction per perspective player
    half_length = 0.5 * np.asarray(rec.pitch[:, 0], float)  # (T,)
    ball = np.asarray(rec.ball_pos, float)[:, :2]
    pos = np.asarray(rec.player_pos, float)[:, :, :2]
    # goal centres per perspective: away (attacked) at +sign * L/2, home at -sign * L/2
    away_goal = np.stack([sign[None, :] * half_length[:, None], np.zeros((len(ball), n))], -1)
    home_goal = -away_goal
    out: dict[str, np.ndarray] = {}

    ball_x = ball[:, None, 0] * sign[None, :]  # (T, n), >0 in the perspective's away half
    out["ball_close_to_away_goal"] = np.linalg.norm(ball[:, None] - away_goal, axis=-1) <= CLOSE
    out["ball_close_to_home_goal"] = np.linalg.norm(ball[:, None] - home_goal, axis=-1) <= CLOSE
    out["ball_in_away_half"] = ball_x > 0
    out["ball_in_home_half"] = ball_x < 0

    # per (perspective i, other j) quantities, shape (T, i, j)
    px = pos[:, None, :, 0] * sign[None, :, None]
    d_away = np.linalg.norm(pos[:, None, :, :] - away_goal[:, :, None, :], axis=-1)
    d_home = np.linalg.norm(pos[:, None, :, :] - home_goal[:, :, None, :], axis=-1)
    d_ball = np.linalg.norm(pos - ball[:, None], axis=-1)[:, None, :].repeat(n, axis=1)
    fallen = np.asarray(rec.fallen, bool)[:, None, :].repeat(n, axis=1)
    me = np.eye(n, dtype=bool)[None]
    mate = (team[:, None] == team[None, :])[None] & ~me
    opp = (team[:, None] != team[None, :])[None]
    groups = {"agent": me, "teammate": mate, "opponent": opp}

    def anyof(values: np.ndarray, group: np.ndarray) -> np.ndarray:
        return np.any(values & group, axis=-1)

    for who, g in groups.items():
        out[f"{who}_close_to_away_goal"] = anyof(d_away <= CLOSE, g)
        out[f"{who}_close_to_home_goal"] = anyof(d_home <= CLOSE, g)
        out[f"{who}_close_to_ball"] = anyof(d_ball <= CLOSE, g)
        for key, d in (("away_goal", d_away), ("home_goal", d_home), ("ball", d_ball)):
            closest = np.argmin(d, axis=-1)  # (T, i)
            out[f"{who}_closest_to_{key}"] = np.take_along_axis(
                np.broadcast_to(g, d.shape), closest[..., None], axis=-1)[..., 0]
        if who == "agent":
            out["agent_on_ground"] = anyof(fallen, g)
            out["agent_in_away_half"] = anyof(px > 0, g)
            out["agent_in_home_half"] = anyof(px < 0, g)
        else:
            out[f"{who}_on_ground"] = anyof(fallen, g)
            out[f"{who}_in_home_half"] = anyof(px < 0, g)
            out[f"{who}_in_away_half"] = anyof(px > 0, g)

    kicks = _touch_features(rec)
    out["dribbling"] = kicks["dribbling"]
    for d in PASS_RANGES:
        out[f"passing_{d:g}m"] = kicks[f"passing_{d:g}m"]
    out["shooting"] = kicks["shooting"]
    inter = kicks["intercepting"][:, None, :].repeat(n, axis=1)  # (T, i, j)
    out["agent_intercepting"] = anyof(inter, me)
    out["teammate_intercepting"] = anyof(inter, mate)
    out["opponent_intercepting"] = anyof(inter, opp)
    return {name: out[name] for name in FEATURE_NAMES}


#: Mutually exclusive labels of ``decision_tree_labels``, in priority order.
LABELS: tuple[str, ...] = (
    "agent on the ground", "teammate on the ground", "shooting", "dribbling", "passing",
    *[f"{who} closest to ball, ball in {half} half" for who in ("agent", "teammate", "opponent")
      for half in ("home", "away")],
)


def decision_tree_labels(features: dict[str, np.ndarray]) -> np.ndarray:
    """(T, n) int index into ``LABELS``: the first node of the tree that holds.

    Agent on the ground > teammate on the ground > shooting > dribbling > passing (>= 5 m) >
    {agent, teammate, opponent} closest to the ball x ball in {home, away} half (a ball
    exactly on the centre line counts as home).
    """
    shape = features["agent_on_ground"].shape
    labels = np.full(shape, -1, int)
    order = ["agent_on_ground", "teammate_on_ground", "shooting", "dribbling", "passing_5m"]
    for k, name in enumerate(order):
        labels[(labels < 0) & features[name]] = k
    k = len(order)
    for who in ("agent", "teammate", "opponent"):
        for away in (False, True):
            hit = features[f"{who}_closest_to_ball"] & (features["ball_in_away_half"] == away)
            labels[(labels < 0) & hit] = k
            k += 1
    labels[labels < 0] = len(order)  # unreachable: someone is always closest
    return labels


def future(values: np.ndarray, horizon: int) -> np.ndarray:
    """Rows t of ``values[t + horizon]`` for t < T - horizon (the future feature)."""
    if horizon < 0:
        raise ValueError(f"horizon must be >= 0 steps, got {horizon}")
    return values[horizon:]
