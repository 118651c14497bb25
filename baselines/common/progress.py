"""Progress bars that behave in terminals and in log files.

In a terminal ``progress`` is a normal tqdm bar; when standard error is not a
terminal (a log file, CI, ``nohup``) the bar redraws at most once a minute, so logs
get a line a minute instead of thousands. ``HUMANOID_FOOTBALL_PROGRESS=0`` turns
bars off, ``=1`` forces terminal behaviour.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Iterable
from typing import Any

#: Seconds between redraws when output is not a terminal.
LOG_REFRESH_SECONDS = 60.0


def progress(iterable: Iterable | None = None, **kwargs: Any):
    """``tqdm(iterable, **kwargs)`` with terminal-aware defaults (see the module docstring)."""
    from tqdm.auto import tqdm

    setting = os.environ.get("HUMANOID_FOOTBALL_PROGRESS")
    if setting == "0":
        kwargs.setdefault("disable", True)
    elif setting != "1" and not sys.stderr.isatty():
        kwargs.setdefault("mininterval", LOG_REFRESH_SECONDS)
        kwargs.setdefault("maxinterval", LOG_REFRESH_SECONDS)
    kwargs.setdefault("dynamic_ncols", True)
    return tqdm(iterable, **kwargs)
