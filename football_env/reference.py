"""dm_control's own soccer environment with our walkers: the peer for fidelity
tests and speed benchmarks.

The mocap initializer that dm_control's ``soccer.load`` gives humanoids (it
downloads a 488 MB file) is replaced by the walkers' upright pose; everything
else is dm_control's ``MultiturnTask`` with the ball-only field box.
"""

from __future__ import annotations

from dm_control import composer
from dm_control.locomotion import soccer
from dm_control.locomotion.soccer import team as dm_team

from football_env import constants
from football_env.walkers import make_walker


def dm_control_soccer(walker_version: str = "2019", team_size: int = 2,
                      half_size: tuple[float, float] | None = None, seed: int = 0):
    """A ``composer.Environment`` of dm_control soccer, 30 ms control.

    ``half_size`` fixes the arena half extents; ``None`` samples dm_control's
    MINI_FOOTBALL range for the number of players.
    """
    players = []
    for team, team_enum in (("home", dm_team.Team.HOME), ("away", dm_team.Team.AWAY)):
        for i in range(team_size):
            walker = make_walker("humanoid", walker_version, team, i, f"{team}_{i}")
            players.append(soccer.Player(team_enum, walker))
    if half_size is None:
        num = 2 * team_size
        low = soccer._area_to_size(constants.MIN_AREA_PER_PLAYER * num)
        high = soccer._area_to_size(constants.MAX_AREA_PER_PLAYER * num)
    else:
        low = high = half_size
    arena = soccer.RandomizedPitch(min_size=low, max_size=high, field_box=True,
                                   goal_size=soccer.MINI_FOOTBALL_GOAL_SIZE)
    task = soccer.MultiturnTask(players=players, arena=arena, ball=soccer.regulation_soccer_ball(),
                                control_timestep=constants.CONTROL_TIMESTEP)
    return composer.Environment(task, time_limit=1e6, random_state=seed)
