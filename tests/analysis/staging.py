"""Constructed recordings with known answers for the analysis tests."""

from __future__ import annotations

from typing import Any

import numpy as np

from baselines.analysis.recording import Recording


class Stage:
    """Mutable arrays for a staged episode; ``build()`` makes the :class:`Recording`.

    Players start far apart, upright and still; the ball rests at the centre.
    """

    def __init__(self, n_steps: int, team_size: int = 2, dt: float = 0.03,
                 length: float = 40.0, width: float = 30.0,
                 teams: dict[str, str] | None = None) -> None:
        n = 2 * team_size
        self.team_size, self.dt, self.teams = team_size, dt, teams
        self.time = np.arange(n_steps) * dt
        self.ball_pos = np.zeros((n_steps, 3))
        self.ball_pos[:, 2] = 0.11
        self.ball_vel = np.zeros((n_steps, 3))
        base = np.array([[-15.0, -10.0], [-15.0, 10.0], [15.0, -10.0], [15.0, 10.0],
                         [-5.0, 0.0], [5.0, 0.0]])[:n] if n <= 6 else np.random.rand(n, 2)
        self.player_pos = np.zeros((n_steps, n, 3))
        self.player_pos[:, :, :2] = base[: n]
        self.player_pos[:, :, 2] = 0.9
        self.player_vel = np.zeros((n_steps, n, 3))
        self.player_quat = np.tile([1.0, 0, 0, 0], (n_steps, n, 1))
        self.fallen = np.zeros((n_steps, n), bool)
        self.touch = np.zeros((n_steps, n), bool)
        self.last_touch = np.full(n_steps, -1)
        self.goal = np.zeros(n_steps, int)
        self.pitch = np.tile([length, width, 6.0, 2.0], (n_steps, 1))

    def kick(self, player: int, step: int, to: tuple[float, float], arrive: int) -> None:
        """``player`` touches the ball at ``step``; it rolls straight to ``to`` by ``arrive``."""
        start = self.ball_pos[step, :2].copy()
        self.touch[step, player] = True
        self.player_pos[step, player, :2] = start
        frac = np.clip((np.arange(len(self.time)) - step) / (arrive - step), 0.0, 1.0)
        self.ball_pos[step:, :2] = start + frac[step:, None] * (np.asarray(to) - start)
        self.ball_vel[step + 1:arrive + 1, :2] = (np.asarray(to) - start) / ((arrive - step)
                                                                             * self.dt)
        self.ball_vel[arrive + 1:, :2] = 0.0
        self.last_touch[step:] = player

    def receive(self, player: int, step: int) -> None:
        """``player`` touches the (arriving) ball at ``step``; the ball stops there."""
        self.touch[step, player] = True
        self.player_pos[step:, player, :2] = self.ball_pos[step, :2]
        self.ball_pos[step:, :2] = self.ball_pos[step, :2]
        self.ball_vel[step:] = 0.0
        self.last_touch[step:] = player

    def build(self, **overrides: Any) -> Recording:
        n = 2 * self.team_size
        agents = tuple(f"home_{i}" for i in range(self.team_size)) + tuple(
            f"away_{i}" for i in range(self.team_size))
        fields = dict(agents=agents[:n], team_size=self.team_size, control_timestep=self.dt,
                      time=self.time, ball_pos=self.ball_pos, ball_vel=self.ball_vel,
                      player_pos=self.player_pos, player_vel=self.player_vel,
                      player_quat=self.player_quat, fallen=self.fallen, touch=self.touch,
                      last_touch=self.last_touch, goal=self.goal, pitch=self.pitch,
                      metadata={"teams": self.teams} if self.teams else {})
        fields.update(overrides)
        return Recording(**fields)
