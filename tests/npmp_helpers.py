"""Test helper: a small random NPMP decoder file that fits the drills (safetensors + JSON)."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np


def make_drill_decoder(folder: Path, env_id: str = "HumanoidFollow-v0", latent_size: int = 60,
                       seed: int = 0, name: str = "decoder", **env_kwargs) -> Path:
    """Writes ``folder/<name>.safetensors`` (+ ``.json``): an untrained NPMP decoder whose
    proprioception layout, walker version and control timestep are the drill's."""
    import torch

    import drills  # noqa: F401  (registers the drill ids)
    from baselines.npmp.export import decoder_metadata, save_decoder
    from baselines.npmp.model import NPMP

    env = gym.make(env_id, **env_kwargs)
    base = env.unwrapped
    keys = list(base.proprio_keys)
    sizes = [int(np.prod(env.observation_space[k].shape)) for k in keys]
    actions = int(env.action_space.shape[0])
    version, dt = base.walker_version, base.control_timestep
    env.close()
    torch.manual_seed(seed)
    model = NPMP(sum(sizes), 10, actions, latent_size=latent_size, encoder_hidden=(16,),
                 decoder_hidden=(32, 32))
    path = Path(folder) / f"{name}.safetensors"
    save_decoder(model, path, decoder_metadata(model, keys, sizes, version, dt))
    return path
