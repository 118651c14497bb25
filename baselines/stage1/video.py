"""Short mp4s of the motor prior (``python -m baselines.stage1 evaluate``, the video extra).

``decoder_tracking.mp4``: the decoder in the loop, driven by the encoder, tracking the
longest training snippet from its start; ``random_latents.mp4``: random AR(1) latents through
the exported decoder from a standing pose (one free run of ``evaluate.compare_random``,
until the walker is down).
A free camera follows the walker from the side. Clips end where the episode ends.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from pathlib import Path

import mujoco
import numpy as np

from baselines.analysis.video import write_frames
from football_env.gl import open_renderer

#: Frame size and camera of the videos (software rendering on the CPU is fast at this size).
WIDTH, HEIGHT, DISTANCE, ELEVATION = 320, 240, 3.5, -15.0


def _frames(env, step: Callable[[], bool], max_steps: int) -> Iterator[np.ndarray]:
    """Frames of ``env.scene`` before each ``step()`` call, until it returns False."""
    scene, root = env.scene, env.kin.root_body
    renderer = open_renderer(scene.model, HEIGHT, WIDTH)  # RenderingUnavailable without GL
    camera = mujoco.MjvCamera()
    camera.type, camera.distance = mujoco.mjtCamera.mjCAMERA_FREE, DISTANCE
    camera.azimuth, camera.elevation = 90.0, ELEVATION
    try:
        for _ in range(max_steps):
            camera.lookat[:] = scene.data.xpos[root]
            renderer.update_scene(scene.data, camera=camera)
            renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = 0
            yield renderer.render().copy()
            if not step():
                break
    finally:
        renderer.close()


def tracking_video(env, policy, path: str | Path) -> Path:
    """``policy`` (dict observation -> controls) tracking ``env``'s snippet from its start."""
    obs, _ = env.reset(seed=0, options={"start_step": 0})
    if hasattr(policy, "reset"):
        policy.reset()
    state = {"obs": obs}

    def step() -> bool:
        state["obs"], _, terminated, truncated, _ = env.step(policy(state["obs"]))
        return not (terminated or truncated)

    return write_frames(_frames(env, step, env.final_step + 1), path,
                        1.0 / env.control_timestep)


def free_run_video(env, policy, path: str | Path, max_steps: int, height: float) -> Path:
    """``policy`` (proprioception dict -> controls) from the first clip's first pose."""
    env.reset(options={"clip": 0, "start_step": 0})
    if hasattr(policy, "reset"):
        policy.reset()

    def step() -> bool:
        return bool(env.apply(policy(env.proprioception()))
                    and env.scene.data.xpos[env.kin.root_body, 2] >= height)

    return write_frames(_frames(env, step, max_steps), path, 1.0 / env.control_timestep)


def write_videos(snippets: list, held_out: set[str], cfg, model, decoder_path: str | Path,
                 out_dir: str | Path) -> list[Path]:
    """Both videos into ``out_dir``: the longest training snippet (the first of equals); the
    free run lasts at most ``cfg.eval.max_steps``, as in the evaluation."""
    from baselines.stage1.evaluate import (
        npmp_tracking_policy,
        random_latent_policy,
        standing_env,
        upright_height,
    )
    from baselines.stage1.experts import make_env
    from wrappers.npmp import NPMPDecoder

    out_dir = Path(out_dir)
    training = [s for s in snippets if s.name not in held_out] or snippets
    snippet = max(training, key=lambda s: s.num_steps)
    tracking = make_env(snippet, cfg, random_start=False).unwrapped
    paths = [tracking_video(tracking, npmp_tracking_policy(model, tracking.proprio_keys),
                            out_dir / "decoder_tracking.mp4")]
    decoder = NPMPDecoder.load(decoder_path)
    policy = random_latent_policy(decoder, np.random.default_rng([cfg.seed, 1]))
    paths.append(free_run_video(standing_env(snippets, cfg), policy,
                                out_dir / "random_latents.mp4", cfg.eval.max_steps,
                                upright_height(cfg.walker_version)))
    return paths
