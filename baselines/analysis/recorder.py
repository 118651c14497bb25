"""Recording matches from a live environment into :class:`Recording` files.

:class:`RecordingBuilder` is the callback-style core (feed it ``env.match_state()`` after each
reset/step); :class:`RecordingWrapper` wraps a PettingZoo parallel env and writes one file per
episode. Works for any policy: the recorder only reads the env, never the learner.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from baselines.analysis.recording import PITCH_FIELDS, Recording, save_recording
from football_env.rewards import channels_in

_STATE_KEYS = ("ball_pos", "ball_vel", "player_pos", "player_vel", "player_quat", "fallen",
               "touch")


class RecordingBuilder:
    """Accumulates per-step match states and reward channels into a :class:`Recording`."""

    def __init__(self, agents: list[str] | tuple[str, ...], team_size: int,
                 control_timestep: float, metadata: Mapping[str, Any] | None = None,
                 record_qpos: bool = True) -> None:
        self.agents = tuple(agents)
        self.team_size = int(team_size)
        self.control_timestep = float(control_timestep)
        self.metadata = dict(metadata or {})
        self.record_qpos = record_qpos
        self._rows: list[dict[str, Any]] = []
        self._reward_names: list[str] = []

    def __len__(self) -> int:
        return len(self._rows)

    def add(self, state: Mapping[str, Any], pitch: Mapping[str, float],
            reward_channels: Mapping[str, Mapping[str, float]] | None = None) -> None:
        """Append one step: ``state`` is ``env.match_state()``, ``reward_channels`` maps agent
        name to its channels {name: float}, ``football_env.rewards.channels_in(infos[agent])``
        (None on the reset row)."""
        row = {key: np.asarray(state[key]) for key in _STATE_KEYS}
        row["time"] = float(state["time"])
        row["last_touch"] = int(state.get("last_touch", -1))
        row["goal"] = int(state.get("goal", 0))
        row["pitch"] = np.array([pitch[k] for k in PITCH_FIELDS], dtype=np.float64)
        if self.record_qpos and "qpos" in state:
            row["qpos"] = np.asarray(state["qpos"], dtype=np.float64)
        channels = reward_channels or {}
        for agent_channels in channels.values():
            for name in agent_channels:
                if name not in self._reward_names:
                    self._reward_names.append(name)
        row["rewards"] = channels
        self._rows.append(row)

    def build(self) -> Recording:
        if not self._rows:
            raise ValueError("no steps recorded")
        rows = self._rows

        def stack(key: str, dtype: Any) -> np.ndarray:
            return np.stack([np.asarray(r[key], dtype=dtype) for r in rows])

        rewards = np.zeros((len(rows), len(self.agents), len(self._reward_names)), np.float32)
        for t, row in enumerate(rows):
            for i, agent in enumerate(self.agents):
                channels = row["rewards"].get(agent, {})
                for k, name in enumerate(self._reward_names):
                    rewards[t, i, k] = channels.get(name, 0.0)
        qpos = stack("qpos", np.float64) if all("qpos" in r for r in rows) else None
        return Recording(
            agents=self.agents, team_size=self.team_size,
            control_timestep=self.control_timestep,
            time=np.array([r["time"] for r in rows]),
            ball_pos=stack("ball_pos", np.float32), ball_vel=stack("ball_vel", np.float32),
            player_pos=stack("player_pos", np.float32),
            player_vel=stack("player_vel", np.float32),
            player_quat=stack("player_quat", np.float32),
            fallen=stack("fallen", bool), touch=stack("touch", bool),
            last_touch=np.array([r["last_touch"] for r in rows], np.int16),
            goal=np.array([r["goal"] for r in rows], np.int8),
            pitch=stack("pitch", np.float32),
            reward_names=tuple(self._reward_names), rewards=rewards, qpos=qpos,
            metadata=self.metadata,
        )


def env_config(env: Any) -> dict[str, Any]:
    """The env's constructor settings that are plain JSON values (walker, team size, ...), so
    a replay can rebuild a matching env. Reads ``env.config`` if the env offers it."""
    raw = getattr(env, "config", None) or {}
    return {k: v for k, v in dict(raw).items()
            if isinstance(v, (str, int, float, bool)) or v is None}


class RecordingWrapper:
    """Wraps a football parallel env; writes each finished episode to ``out_dir``.

    Files are named ``{prefix}_{k:04d}.npz`` (``k`` counts episodes of this wrapper);
    ``paths`` lists those written. Attribute access falls through to the wrapped env.
    """

    def __init__(self, env: Any, out_dir: str | os.PathLike[str], prefix: str = "match",
                 metadata: Mapping[str, Any] | None = None, record_qpos: bool = True) -> None:
        self.env = env
        self.out_dir = Path(out_dir)
        self.prefix = prefix
        self.metadata = dict(metadata or {})
        self.record_qpos = record_qpos
        self.paths: list[Path] = []
        self._builder: RecordingBuilder | None = None
        self._seed: int | None = None

    def __getattr__(self, name: str) -> Any:
        return getattr(self.env, name)

    def _team_size(self) -> int:
        return len(self.env.possible_agents) // 2

    def reset(self, seed: int | None = None, options: dict | None = None) -> tuple[dict, dict]:
        self.finish()
        obs, infos = self.env.reset(seed=seed, options=options)
        metadata = {"env": env_config(self.env), **self.metadata, "seed": seed}
        self._builder = RecordingBuilder(self.env.possible_agents, self._team_size(),
                                         self.env.control_timestep, metadata, self.record_qpos)
        self._builder.add(self.env.match_state(), self.env.pitch())
        return obs, infos

    def step(self, actions: dict) -> tuple[dict, dict, dict, dict, dict]:
        obs, rewards, terminations, truncations, infos = self.env.step(actions)
        if self._builder is not None:
            channels = {a: channels_in(info) for a, info in infos.items()}
            self._builder.add(self.env.match_state(), self.env.pitch(), channels)
            done = [terminations.get(a, False) or truncations.get(a, False) for a in terminations]
            if not self.env.agents or (done and all(done)):
                self.finish()
        return obs, rewards, terminations, truncations, infos

    def finish(self) -> Path | None:
        """Write the episode in progress (if any steps were played); returns its path."""
        builder, self._builder = self._builder, None
        if builder is None or len(builder) < 2:
            return None
        path = save_recording(builder.build(),
                              self.out_dir / f"{self.prefix}_{len(self.paths):04d}.npz")
        self.paths.append(path)
        return path

    def close(self) -> None:
        self.finish()
        self.env.close()


def play_episode(env: RecordingWrapper, policies: Mapping[str, Any] | None = None,
                 seed: int | None = None, bar: Any = None) -> Path | None:
    """Play one episode of a wrapped env; returns its file. ``policies`` maps every agent to
    a ``policy(observation) -> action`` with ``reset()`` (``football_env.policies``);
    None plays uniform random actions (seeded by ``seed``). ``bar`` (a progress bar,
    ``baselines.common.progress``) is advanced by one per step."""
    from football_env.policies import RandomPolicy

    if policies is None:
        seeds = np.random.SeedSequence(seed).spawn(len(env.possible_agents))
        policies = {a: RandomPolicy(env.action_space(a), s)
                    for a, s in zip(env.possible_agents, seeds)}
    obs, _ = env.reset(seed=seed)
    for policy in policies.values():
        policy.reset()
    n_paths = len(env.paths)
    while env.agents:
        actions = {a: policies[a](obs[a]) for a in env.agents}
        obs, *_ = env.step(actions)
        if bar is not None:
            bar.update(1)
    env.finish()
    return env.paths[-1] if len(env.paths) > n_paths else None
