"""Replaying a recording: render its recorded physics configurations (``qpos``) into frames and
an mp4. Needs the simulator (``football_env``) and imageio-ffmpeg."""

from __future__ import annotations

import os
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import Any

import numpy as np

from baselines.analysis.recording import Recording

REPLAY_SETTINGS = ("walker", "walker_version")


def make_render_env(rec: Recording, **kwargs: Any) -> Any:
    """A football env able to render ``rec``'s configurations (``render_mode='rgb_array'``),
    with the walker recorded in ``metadata['env']``; ``kwargs`` go to ``parallel_env``."""
    import football_env

    recorded = rec.metadata.get("env", {})
    settings = {k: recorded[k] for k in REPLAY_SETTINGS if k in recorded}
    env = football_env.parallel_env(**{"team_size": rec.team_size, **settings,
                                       "render_mode": "rgb_array", **kwargs})
    env.reset(seed=int(rec.metadata.get("seed") or 0))
    return env


def replay_frames(rec: Recording, env: Any, stride: int = 1, scoreboard: bool = True
                  ) -> Iterator[np.ndarray]:
    """Frames of every ``stride``-th recorded step, via ``env.render_qpos(qpos, pitch)``,
    with the score and clock drawn top left (``scoreboard``; team labels of the recording)."""
    from football_env.render import overlay_scoreboard

    if rec.qpos is None:
        raise ValueError("recording has no qpos; record with record_qpos=True to replay it")
    goals = np.asarray(rec.goal)
    score = np.stack([np.cumsum(goals > 0), np.cumsum(goals < 0)], axis=1)
    labels = (rec.team_label(0), rec.team_label(1))
    for t in range(0, rec.n_steps, stride):
        frame = np.asarray(env.render_qpos(rec.qpos[t], rec.pitch_dict(t)))
        if scoreboard:
            frame = overlay_scoreboard(frame, tuple(int(g) for g in score[t]),
                                       float(rec.time[t]), labels)
        yield frame


def write_frames(frames: Iterable[np.ndarray], path: str | os.PathLike[str], fps: float
                 ) -> Path:
    """Encode RGB frames to an mp4 at ``path`` (temp file + ``os.replace``)."""
    import imageio.v2 as imageio

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.stem}.{os.getpid()}.tmp{path.suffix or '.mp4'}")
    try:
        with imageio.get_writer(tmp, fps=fps, codec="libx264", macro_block_size=2) as writer:
            for frame in frames:
                writer.append_data(frame)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    return path


def write_video(rec: Recording, path: str | os.PathLike[str], env: Any = None,
                stride: int = 1, fps: float | None = None) -> Path:
    """Write the replay of ``rec`` to ``path`` (mp4). Real time by default:
    ``fps = 1 / (control_timestep * stride)``. Creates (and closes) a render env if none is
    given."""
    own_env = env is None
    env = make_render_env(rec) if own_env else env
    try:
        return write_frames(replay_frames(rec, env, stride), path,
                            fps or 1.0 / (rec.control_timestep * stride))
    finally:
        if own_env:
            env.close()
