"""Humanoid drill priors shipped as package data (``baselines/stage2/data/<drill>.*``).

The paper's football agents are regularised toward four drill priors (Sec. 3.3-3.4).
When the package ships trained humanoid priors (``<drill>.safetensors`` + ``.json``, role
``drill_prior``, distilled through a shipped NPMP decoder), ``--preset paper`` uses them
without being told; ``shipped_drill_priors`` lists those that fit a decoder. None ship yet
(the folder holds only its README): the paper preset then needs ``--priors`` (a Stage 2 run's
``DIR/priors/*.safetensors``) and says so in one line. No torch needed.
"""

from __future__ import annotations

import importlib.resources
import json
from pathlib import Path

from baselines.common.files import file_sha256

#: Drills whose priors Stage 3 regularises to, in the order a run lists them.
PRIOR_DRILLS = ("follow", "dribble", "kick_to_target", "shoot")


def shipped_priors_dir() -> Path:
    return Path(str(importlib.resources.files("baselines") / "stage2" / "data"))


def shipped_drill_priors(decoder: str | Path) -> list[Path]:
    """The shipped drill priors distilled through ``decoder`` (a file, or a shipped decoder's
    name), in :data:`PRIOR_DRILLS` order; ``[]`` when none ship."""
    folder = shipped_priors_dir()
    candidates = [folder / f"{d}.safetensors" for d in PRIOR_DRILLS]
    present = [p for p in candidates if p.is_file() and p.with_suffix(".json").is_file()]
    if not present:
        return []
    from wrappers.npmp import SHIPPED_DECODERS, shipped_decoder_path

    path = Path(decoder)
    for version, file in SHIPPED_DECODERS.items():
        if str(decoder) == Path(file).stem:
            path = shipped_decoder_path(version)
    digest = file_sha256(path)
    out = []
    for prior in present:
        meta = json.loads(prior.with_suffix(".json").read_text())
        if meta.get("role") == "drill_prior" and meta.get("decoder_sha256") == digest:
            out.append(prior)
    return out
