"""Optional dependencies: an import error that names the extra to install, in one line.

``require(module, purpose)`` imports a module of an extra or raises ``MissingExtra`` (a
``ModuleNotFoundError``) whose message gives both install forms, that of a checkout
(``pip install -e ".[npmp]"``) and that of the package (``pip install
"humanoid-football[npmp]"``). Commands wrap their body in
``baselines.common.commands.one_line_errors(command)``, which turns ``MissingExtra``, or a bare
``ModuleNotFoundError`` of a module an extra provides, into that one line instead of a
traceback.
"""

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
    "imageio_ffmpeg": "video",
    "ray": "ray",
    "torchrl": "torchrl",
    "tensordict": "torchrl",
    "supersuit": "supersuit",
}


class MissingExtra(ModuleNotFoundError):
    """A module of one of this package's extras is not installed (the message says which)."""


def install_hint(extra: str) -> str:
    """Both ways of installing ``extra``: from a checkout and from the package index."""
    return (f'pip install "humanoid-football[{extra}]" '
            f'(from a checkout: pip install -e ".[{extra}]")')


def missing_message(module: str, purpose: str = "") -> str:
    """One line: ``module`` is needed (``purpose``) and how to install it."""
    top = module.split(".")[0]
    extra = EXTRA_OF_MODULE.get(top)
    needed = f" {purpose}" if purpose else ""
    hint = (f"install the {extra} extra: {install_hint(extra)}" if extra
            else f"install it with: pip install {top}")
    return f"{module!r} is needed{needed}; {hint}"


def require(module: str, purpose: str = "") -> ModuleType:
    """Imports ``module``; if it is missing, raises ``MissingExtra`` saying which extra of this
    package provides it (``purpose`` says what needed it)."""
    try:
        return importlib.import_module(module)
    except ModuleNotFoundError as error:
        top = module.split(".")[0]
        if error.name is not None and error.name.split(".")[0] != top:
            raise
        raise MissingExtra(missing_message(module, purpose), name=module) from error


def lazy_exports(package: str, exports: dict[str, str]):
    """Module ``__getattr__`` and ``__dir__`` for a package whose public names live in
    submodules built on an extra: ``exports`` maps a name to its submodule, imported on first
    use, so that ``python -m package`` and ``import package`` work without the extra (the
    one-line ``MissingExtra`` comes when a name is used)."""

    def __getattr__(name: str):
        if name not in exports:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        try:
            module = importlib.import_module(f"{package}.{exports[name]}")
        except ModuleNotFoundError as error:
            top = (error.name or "").split(".")[0]
            if isinstance(error, MissingExtra) or top not in EXTRA_OF_MODULE:
                raise
            raise MissingExtra(missing_message(top, f"by {package}.{name}"),
                               name=error.name) from error
        return getattr(module, name)

    def __dir__() -> list[str]:
        return sorted(exports)

    return __getattr__, __dir__
