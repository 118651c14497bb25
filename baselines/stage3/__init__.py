"""Stage 3 of the paper: the football population (Sec. 3.4, 4.1, 4.2, 7).

``python -m baselines.stage3 --help``; ``Stage3Run`` (``baselines.stage3.train``) is the
resumable orchestrator, ``Stage3Config`` and its presets live in ``baselines.stage3.config``.
"""

from baselines.stage3.config import ABLATIONS, PRESETS, Stage3Config

__all__ = ["ABLATIONS", "PRESETS", "Stage3Config"]
