"""Imports of optional dependencies with an error that names the extra to install."""

from __future__ import annotations

import importlib
from types import ModuleType

#: Which ``pip install "humanoid-football[EXTRA]"`` provides a module.
EXTRA_OF_MODULE = {
    "torch": "train",
    "stable_baselines3": "train",
    "h5py": "train",
    "scipy": "train",
    "safetensors": "npmp",
    "matplotlib": "analysis",
    "mplsoccer": "analysis",
    "sklearn": "analysis",
    "imageio": "video",
    "ray": "ray",
    "torchrl": "torchrl",
}


def require(module: str, purpose: str = "") -> ModuleType:
    """Imports ``module``; if it is missing, raises ``ModuleNotFoundError`` saying which extra
    of this package provides it (``purpose`` says what needed it)."""
    try:
        return importlib.import_module(module)
    except ModuleNotFoundError as error:
        top = module.split(".")[0]
        if error.name is not None and error.name.split(".")[0] != top:
            raise
        extra = EXTRA_OF_MODULE.get(top)
        needed = f" {purpose}" if purpose else ""
        hint = (f'install it with: pip install "humanoid-football[{extra}]"' if extra
                else f"install it with: pip install {top}")
        raise ModuleNotFoundError(f"{module!r} is needed{needed}; {hint}", name=module) from error
