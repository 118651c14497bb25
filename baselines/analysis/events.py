"""Ball events derived from a recording: touches, passes and interceptions.

Definitions (paper Table "Behaviour statistics" footnote and Appendix "Behavior Statistics",
made precise here where the paper is vague):

* A *touch* is a maximal run of consecutive steps in which one player's ``touch`` flag is set
  (within one play segment). Touches starting in the same step are ordered by player index,
  except that the env's ``last_touch`` player of that step goes last.
* A *play segment* runs from a kickoff to the step in which a goal is scored; after a goal
  play restarts, so events never link across segments. The env records the kickoff state in
  the row of the goal step but keeps that step's touches, so a goal row's state belongs to
  the new segment and its touches to the old one (their ball position is the previous row's).
* A *transition* is a pair of consecutive touches, in one segment, by two different players.
  It is a *pass* if they are teammates and an *interception* if they are opponents
  (credited to the second toucher's team).
* The *range* of a transition is the horizontal straight-line distance the ball travels from
  the end of the first touch (the step the ball leaves the passer) to the start of the second.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from baselines.analysis.recording import Recording


@dataclass(frozen=True)
class Touch:
    player: int
    team: int
    start: int  # first step of contact
    end: int  # last step of contact
    segment: int


@dataclass(frozen=True)
class Transition:
    """Consecutive touches by two different players within one play segment."""

    first: Touch
    second: Touch
    start_pos: np.ndarray  # (2,) ball xy when it leaves the first player
    end_pos: np.ndarray  # (2,) ball xy when the second player touches it

    @property
    def range(self) -> float:
        return float(np.linalg.norm(self.end_pos - self.start_pos))

    @property
    def is_pass(self) -> bool:
        return self.first.team == self.second.team

    @property
    def is_interception(self) -> bool:
        return self.first.team != self.second.team


def segments(rec: Recording) -> np.ndarray:
    """(T,) play-segment index of each recorded *state*; a goal row holds the new kickoff."""
    return np.cumsum(np.asarray(rec.goal) != 0).astype(int)


def event_segments(rec: Recording) -> np.ndarray:
    """(T,) play-segment index of the *events* (touches) of each step."""
    return segments(rec) - (np.asarray(rec.goal) != 0)


def state_row(rec: Recording, t: int) -> int:
    """Row holding the state in which the events of step ``t`` happened (the row before for a
    goal step, whose row already shows the restart)."""
    return t - 1 if t > 0 and rec.goal[t] != 0 else t


@lru_cache(maxsize=16)
def touches(rec: Recording) -> tuple[Touch, ...]:
    """All touches in the recording, in time order."""
    seg = event_segments(rec)
    flags = np.asarray(rec.touch, bool)
    team = rec.team
    found: list[tuple[int, int, Touch]] = []
    for i in range(rec.n_players):
        t = 0
        while t < rec.n_steps:
            if not flags[t, i]:
                t += 1
                continue
            end = t
            while end + 1 < rec.n_steps and flags[end + 1, i] and seg[end + 1] == seg[t]:
                end += 1
            last = int(rec.last_touch[t]) == i
            found.append((t, int(last), Touch(i, int(team[i]), t, end, int(seg[t]))))
            t = end + 1
    found.sort(key=lambda item: (item[0], item[1], item[2].player))
    return tuple(item[2] for item in found)


@lru_cache(maxsize=16)
def transitions(rec: Recording) -> tuple[Transition, ...]:
    """Consecutive-touch transitions between different players (passes and interceptions)."""
    ts = touches(rec)
    ball = np.asarray(rec.ball_pos, np.float64)[:, :2]
    out = []
    for a, b in zip(ts[:-1], ts[1:], strict=True):
        if a.segment == b.segment and a.player != b.player:
            out.append(Transition(a, b, ball[state_row(rec, a.end)].copy(),
                                  ball[state_row(rec, b.start)].copy()))
    return tuple(out)


def passes(rec: Recording, team: int | None = None, min_range: float = 0.0) -> list[Transition]:
    """Passes (optionally by ``team``, of range >= ``min_range`` metres)."""
    return [tr for tr in transitions(rec) if tr.is_pass and tr.range >= min_range
            and (team is None or tr.first.team == team)]


def interceptions(rec: Recording, by_team: int) -> list[Transition]:
    """Interceptions won by ``by_team`` (an opponent's touch followed by ``by_team``'s)."""
    return [tr for tr in transitions(rec) if tr.is_interception and tr.second.team == by_team]


def scoring_touches(rec: Recording) -> list[Touch]:
    """Touches immediately resulting in a goal: the last touch of a segment that ended in a
    goal for the toucher's team (own goals are not counted)."""
    last_of_segment: dict[int, Touch] = {}
    for touch in touches(rec):
        last_of_segment[touch.segment] = touch
    seg = event_segments(rec)
    out = []
    for t in np.flatnonzero(np.asarray(rec.goal) != 0):
        scorer = 0 if rec.goal[t] > 0 else 1
        touch = last_of_segment.get(int(seg[t]))
        if touch is not None and touch.team == scorer:
            out.append(touch)
    return out
