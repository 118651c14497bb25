"""wrappers package: API-level adapters (NPMP latent actions, ...)."""

from wrappers.npmp import NPMPDecoder, NPMPLatentAction, NPMPLatentActionParallel

__all__ = ["NPMPDecoder", "NPMPLatentAction", "NPMPLatentActionParallel"]
