"""The training data of NPMP distillation: one noisy expert rollout (paper, Section 3.2).

Stage 1 writes and reads rollouts (``baselines.stage1.rollouts``, file format there);
the dataclass lives here, below it, so ``baselines.npmp`` needs nothing from Stage 1.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class Rollout:
    snippet: str
    start_step: int
    terminated: bool
    proprio: np.ndarray
    reference: np.ndarray
    action: np.ndarray
    applied_action: np.ndarray
    reward: np.ndarray
