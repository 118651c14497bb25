"""Off-ball scoring opportunity (OBSO; Spearman 2018) as in the paper's Appendix "Off-Ball
Scoring Opportunity".

For the team in possession at the moment a pass is made, with ball at ``b``::

    OBSO_p(r) = PPCF_p(r) * T(r) * S(r)

* ``PPCF_p``: potential pitch control of player ``p`` (:mod:`.pitch_control`).
* ``T``: ball transition density, a 2-D Gaussian of the ball displacement (fitted to all
  consecutive touches by two different players, i.e. excluding dribbling, in the attacking
  team's frame) modulated by the attacking team's pitch control raised to ``alpha`` and
  normalised to integrate to 1 over the pitch (units 1/m^2).
* ``S``: probability that a touch at distance ``d`` from the attacked goal immediately results
  in a goal; the empirical (binned) distribution over all touches, shrunk towards a weak prior
  in sparsely populated bins.

*Receiver OBSO* of a pass is ``OBSO_receiver`` evaluated at the receiver's position when the
pass is received, with the field computed at the moment of the pass (1/m^2). *Total receiver
OBSO* integrates the receiver's field over the pitch (a probability). Models are fitted per
team label (agent) from all its recordings, as the paper fits per agent.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field

import numpy as np

from baselines.analysis import events
from baselines.analysis.geometry import PitchGrid, goal_centre, grid_for, horizontal_speed
from baselines.analysis.pitch_control import (
    DEFAULT_BALL_SPEED,
    DEFAULT_PLAYER_SPEED,
    MotionParams,
    player_pitch_control,
)
from baselines.analysis.recording import Recording

OBSO_MIN_PASS_RANGE = 15.0  # m, main-text Table "Behaviour statistics"
SPEARMAN_SIGMA_FRACTION = 23.9 / 105.0  # Spearman's transition sigma relative to pitch length
PRIOR_STRENGTH = 5.0  # pseudo-observations pulling sparse fits towards the defaults


@dataclass(frozen=True)
class TransitionModel:
    """Gaussian ball displacement in the attacking frame (+x towards the attacked goal)."""

    mean: np.ndarray = field(default_factory=lambda: np.zeros(2))
    cov: np.ndarray = field(default_factory=lambda: np.eye(2) * 9.0 ** 2)
    alpha: float = 1.0  # pitch-control exponent (Spearman fits a value close to 1)

    def density(self, ball: np.ndarray, attack_sign: float, points: np.ndarray,
                control: np.ndarray, grid_control: np.ndarray, grid: PitchGrid) -> np.ndarray:
        """Transition density (1/m^2) at ``points``; normalised with the grid values."""
        def weight(p: np.ndarray, c: np.ndarray) -> np.ndarray:
            d = (p - np.asarray(ball, float)[:2]) * attack_sign - self.mean
            m = np.einsum("gi,ij,gj->g", d, np.linalg.inv(self.cov), d)
            return np.exp(-0.5 * m) * np.clip(c, 0.0, None) ** self.alpha

        norm = weight(grid.points, grid_control).sum() * grid.cell_area
        return weight(points, control) / norm if norm > 0 else np.zeros(len(points))


@dataclass(frozen=True)
class ScoreModel:
    """P(goal | a touch at distance d from the attacked goal): per-bin estimates, linearly
    interpolated between bin centres (constant beyond the first and last centre)."""

    edges: np.ndarray
    probability: np.ndarray

    def __call__(self, distance: np.ndarray) -> np.ndarray:
        centres = (self.edges[:-1] + self.edges[1:]) / 2
        return np.interp(distance, centres, self.probability)


def prior_score(distance: np.ndarray) -> np.ndarray:
    """Weak prior P(goal | d): 0.2 at the goal mouth decaying with a 5 m scale."""
    return 0.2 * np.exp(-np.asarray(distance, float) / 5.0)


def fit_score_model(distances: np.ndarray, scored: np.ndarray, bin_width: float = 2.5,
                    max_distance: float = 80.0) -> ScoreModel:
    """Binned empirical goal probability per touch, each bin shrunk towards
    :func:`prior_score` with ``PRIOR_STRENGTH`` pseudo-touches."""
    edges = np.arange(0.0, max_distance + bin_width, bin_width)
    idx = np.clip(np.searchsorted(edges, distances, side="right") - 1, 0, len(edges) - 2)
    n = np.bincount(idx, minlength=len(edges) - 1).astype(float)
    goals = np.bincount(idx, weights=np.asarray(scored, float), minlength=len(edges) - 1)
    prior = prior_score((edges[:-1] + edges[1:]) / 2)
    return ScoreModel(edges, (goals + PRIOR_STRENGTH * prior) / (n + PRIOR_STRENGTH))


@dataclass(frozen=True)
class TeamModel:
    """The OBSO model of one team label (agent), with the amount of data it was fitted on."""

    label: str
    motion: MotionParams
    transition: TransitionModel
    score: ScoreModel
    n_passes: int = 0
    n_transitions: int = 0
    n_touches: int = 0
    n_goals: int = 0


TeamRef = tuple[Recording, int]
"""A team in one recording: (recording, 0 for home / 1 for away)."""


def _pass_ball_speed(rec: Recording, tr: events.Transition) -> float | None:
    steps = slice(tr.first.end + 1, tr.second.start)  # in flight: neither player in contact
    speeds = horizontal_speed(rec.ball_vel[steps])
    return float(speeds.mean()) if speeds.size else None


def fit_team_model(refs: Iterable[TeamRef], label: str = "") -> TeamModel:
    """Fit v_p, v_b, the transition Gaussian and the score model from a team's recordings.

    v_p: mean horizontal speed of the team's players over all steps; v_b: mean ball speed
    while passes travel; transition: mean/covariance of the displacement of every transition
    started by the team. Sparse data is shrunk towards the defaults with ``PRIOR_STRENGTH``
    pseudo-observations (v_b = DEFAULT_BALL_SPEED if no passes; transition sigma = Spearman's
    23.9 m scaled to the mean pitch length, centred on the ball).
    """
    speeds, ball_speeds, moves, dists, scored, lengths = [], [], [], [], [], []
    for rec, team in refs:
        sign = rec.attack_sign(team)
        lengths.append(float(np.mean(rec.pitch[:, 0])))
        speeds.append(horizontal_speed(rec.player_vel[1:, rec.players(team)]).ravel())
        for tr in events.transitions(rec):
            if tr.first.team != team:
                continue
            moves.append((tr.end_pos - tr.start_pos) * sign)
            if tr.is_pass and (v := _pass_ball_speed(rec, tr)) is not None:
                ball_speeds.append(v)
        goal_touches = {(t.player, t.start) for t in events.scoring_touches(rec)}
        ball = np.asarray(rec.ball_pos, float)[:, :2]
        for touch in events.touches(rec):
            if touch.team == team:
                row = events.state_row(rec, touch.end)
                target = goal_centre(float(rec.pitch[row, 0]), sign)
                dists.append(float(np.linalg.norm(ball[row] - target)))
                scored.append((touch.player, touch.start) in goal_touches)
    all_speeds = np.concatenate(speeds) if speeds else np.zeros(0)
    player_speed = float(all_speeds.mean()) if all_speeds.size else DEFAULT_PLAYER_SPEED
    player_speed = max(player_speed, 0.1)
    ball_speed = float(np.mean(ball_speeds)) if ball_speeds else DEFAULT_BALL_SPEED
    sigma0 = SPEARMAN_SIGMA_FRACTION * (np.mean(lengths) if lengths else 40.0)
    moves_arr = np.reshape(moves, (-1, 2))
    n = len(moves_arr)
    mean = moves_arr.sum(0) / (n + PRIOR_STRENGTH)
    scatter = (moves_arr - mean).T @ (moves_arr - mean) if n else np.zeros((2, 2))
    cov = (scatter + PRIOR_STRENGTH * sigma0 ** 2 * np.eye(2)) / (n + PRIOR_STRENGTH)
    return TeamModel(
        label=label,
        motion=MotionParams(player_speed=player_speed, ball_speed=max(ball_speed, 0.1)),
        transition=TransitionModel(mean=mean, cov=cov),
        score=fit_score_model(np.asarray(dists), np.asarray(scored, bool)),
        n_passes=len(ball_speeds), n_transitions=n, n_touches=len(dists),
        n_goals=int(np.sum(scored)),
    )


def fit_models(recordings: Iterable[Recording]) -> dict[str, TeamModel]:
    """One :class:`TeamModel` per team label (``Recording.team_label``) over all recordings."""
    refs: dict[str, list[TeamRef]] = {}
    for rec in recordings:
        for team in range(2):
            refs.setdefault(rec.team_label(team), []).append((rec, team))
    return {label: fit_team_model(r, label) for label, r in refs.items()}


@dataclass(frozen=True)
class ObsoField:
    """All OBSO components at one moment for the attacking team ``team`` (grid values)."""

    grid: PitchGrid
    team: int
    ppcf: np.ndarray  # (n, G) per-player potential pitch control
    transition: np.ndarray  # (G,) ball transition density, 1/m^2
    score: np.ndarray  # (G,) scoring probability
    point_values: np.ndarray  # (n, P) per-player OBSO at the extra points, 1/m^2

    @property
    def team_control(self) -> np.ndarray:
        return self.ppcf[self._players].sum(0)

    @property
    def _players(self) -> np.ndarray:
        n = len(self.ppcf)
        return np.arange(n)[np.repeat(np.arange(2), n // 2) == self.team]

    def player_obso(self, player: int) -> np.ndarray:
        """(G,) OBSO density of ``player`` (1/m^2)."""
        return self.ppcf[player] * self.transition * self.score

    def total(self, player: int) -> float:
        """Spatial integral of the player's OBSO field: probability of scoring via them."""
        return float(self.player_obso(player).sum() * self.grid.cell_area)


def obso_field(rec: Recording, step: int, team: int, models: Mapping[int, TeamModel],
               points: np.ndarray | None = None, nx: int = 48) -> ObsoField:
    """OBSO components at ``step`` for attacking ``team``; ``models[k]`` is team k's model.

    ``points`` (P, 2) are extra locations where per-player OBSO is evaluated exactly (the
    transition density there uses the grid's normalisation).
    """
    grid = grid_for(rec, step, nx)
    extra = np.zeros((0, 2)) if points is None else np.asarray(points, float).reshape(-1, 2)
    targets = np.concatenate([grid.points, extra])
    params = [models[int(k)].motion for k in rec.team]
    attack = models[team]
    ppcf = player_pitch_control(rec.player_pos[step, :, :2], rec.player_vel[step, :, :2],
                                rec.ball_pos[step, :2], targets, params,
                                attack.motion.ball_speed)
    team_control = ppcf[rec.players(team)].sum(0)
    g = len(grid.points)
    sign = rec.attack_sign(team)
    transition = attack.transition.density(rec.ball_pos[step], sign, targets, team_control,
                                           team_control[:g], grid)
    goal = goal_centre(float(rec.pitch[step, 0]), sign)
    score = attack.score(np.linalg.norm(targets - goal, axis=-1))
    values = ppcf[:, g:] * transition[g:] * score[g:]
    return ObsoField(grid, team, ppcf[:, :g], transition[:g], score[:g], values)


@dataclass(frozen=True)
class PassObso:
    transition: events.Transition
    receiver_obso: float  # 1/m^2
    total_receiver_obso: float  # probability


def pass_obso(rec: Recording, models: Mapping[int, TeamModel],
              min_range: float = OBSO_MIN_PASS_RANGE, nx: int = 48) -> list[PassObso]:
    """Receiver and total receiver OBSO of every pass of range >= ``min_range`` metres; the
    field is computed when the ball leaves the passer, the receiver's value is read at the
    receiver's root position when they first touch the ball."""
    out = []
    for tr in events.passes(rec, None, min_range):
        receiver = tr.second.player
        point = rec.player_pos[events.state_row(rec, tr.second.start), receiver, :2]
        f = obso_field(rec, tr.first.end, tr.first.team, models, point[None], nx)
        out.append(PassObso(tr, float(f.point_values[receiver, 0]), f.total(receiver)))
    return out


def models_for(rec: Recording, models: Mapping[str, TeamModel]) -> dict[int, TeamModel]:
    """Map team index -> model for ``rec`` from models keyed by team label."""
    return {k: models[rec.team_label(k)] for k in range(2)}


def _mean_by_team(rec: Recording, values: list[PassObso], attr: str) -> np.ndarray:
    out = np.full(2, np.nan)
    for k in range(2):
        vals = [getattr(v, attr) for v in values if v.transition.first.team == k]
        if vals:
            out[k] = np.mean(vals)
    return out


def receiver_obso(rec: Recording, models: Mapping[str, TeamModel],
                  values: list[PassObso] | None = None) -> np.ndarray:
    """Receiver OBSO: OBSO of the receiver at the point the pass is received, measured at the
    time of the pass, averaged over the team's passes of range 15m or more (1/m^2).

    ``values`` reuses an already computed :func:`pass_obso` list."""
    values = pass_obso(rec, models_for(rec, models)) if values is None else values
    return _mean_by_team(rec, values, "receiver_obso")


def total_receiver_obso(rec: Recording, models: Mapping[str, TeamModel],
                        values: list[PassObso] | None = None) -> np.ndarray:
    """Total receiver OBSO: the receiver's OBSO field integrated over the pitch at the time of
    the pass, averaged over the team's passes of range 15m or more (probability)."""
    values = pass_obso(rec, models_for(rec, models)) if values is None else values
    return _mean_by_team(rec, values, "total_receiver_obso")
