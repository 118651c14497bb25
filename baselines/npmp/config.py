"""Configuration of NPMP distillation (paper, Section 3.2 and appendix "Motion Capture and NPMP
Training Details": encoder MLP 2x1024 to a 60-d latent, decoder MLP 3x1024, AR(1) prior).

It lives here, below ``baselines.stage1`` (which composes it into ``Stage1Config``), so that
``baselines.npmp`` never imports the stage above it.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass
class NPMPConfig:
    latent_size: int = 60
    encoder_hidden: tuple[int, ...] = (1024, 1024)
    decoder_hidden: tuple[int, ...] = (1024, 1024, 1024)
    beta: float = 0.01
    ar_alpha: float = 0.95
    window: int = 32
    batch_size: int = 256
    steps: int = 200_000
    learning_rate: float = 1e-4
    checkpoint_every: int = 2_000
    holdout_fraction: float = 0.2
