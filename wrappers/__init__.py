"""wrappers package: API-level adapters (NPMP latent actions, SB3 vector envs, ...)."""

from typing import Any

from wrappers.npmp import NPMPDecoder, NPMPLatentAction, NPMPLatentActionParallel

__all__ = ["NPMPDecoder", "NPMPLatentAction", "NPMPLatentActionParallel", "SB3VecEnv"]


def __getattr__(name: str) -> Any:
    if name == "SB3VecEnv":  # needs stable-baselines3 (the train extra): imported on use
        from wrappers.sb3_vec import SB3VecEnv

        return SB3VecEnv
    raise AttributeError(f"module 'wrappers' has no attribute {name!r}")
