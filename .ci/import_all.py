"""Imports every public module of the installed package (run it in a venv with the core
dependencies only: ``.ci/core_check.sh``).

The rule it checks (README "Extras"): every package (``football_env``, ``drills``,
``wrappers``, ``baselines`` and each ``baselines.*``) and every core module imports with the
core dependencies alone; a module built on an extra may fail to import only with a
``ModuleNotFoundError`` for a module of one of the package's extras
(``baselines.common.extras.EXTRA_OF_MODULE``), never for anything else (an undeclared
dependency such as Pillow was). Prints one line per module; exits 1 on any other failure.
"""

from __future__ import annotations

import importlib
import importlib.util
import pkgutil
import sys
from pathlib import Path

PACKAGES = ("football_env", "drills", "wrappers", "baselines")


def public_modules() -> list[str]:
    names = []
    for package in PACKAGES:
        names.append(package)
        module = importlib.import_module(package)
        for info in pkgutil.walk_packages(module.__path__, f"{package}."):
            parts = info.name.split(".")
            if parts[-1] == "__main__" or any(p.startswith("_") for p in parts[1:]):
                continue
            names.append(info.name)
    return names


def main() -> int:
    from baselines.common.extras import EXTRA_OF_MODULE

    where = Path(importlib.import_module("football_env").__file__).parent
    print(f"package at {where.parent}")
    failures, needs_extra = [], []
    for name in public_modules():
        try:
            module = importlib.import_module(name)
        except ModuleNotFoundError as error:
            top = (error.name or "").split(".")[0]
            if top in EXTRA_OF_MODULE and not _is_package(name):
                needs_extra.append(name)
                print(f"extra  {name}: needs {top} (the {EXTRA_OF_MODULE[top]} extra)")
                continue
            failures.append(f"{name}: {type(error).__name__}: {error}")
        except Exception as error:  # noqa: BLE001 - report every failure, then exit 1
            failures.append(f"{name}: {type(error).__name__}: {error}")
        else:
            print(f"ok     {name}" + (" (package)" if hasattr(module, "__path__") else ""))
    print(f"{len(needs_extra)} modules need an extra; {len(failures)} failed")
    for failure in failures:
        print(f"FAILED {failure}", file=sys.stderr)
    return 1 if failures else 0


def _is_package(name: str) -> bool:
    spec = importlib.util.find_spec(name)
    return spec is not None and spec.submodule_search_locations is not None


if __name__ == "__main__":
    sys.exit(main())
