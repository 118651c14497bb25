"""Progress bars that behave in terminals and in log files.

In a terminal ``progress`` is a normal tqdm bar. When its output (standard error) is not
a terminal (a log file, CI, ``nohup``) the bar prints a whole line (no carriage returns)
at most every ``LOG_REFRESH_SECONDS``, so logs get a line every few seconds instead of one
redraw per step. ``HUMANOID_FOOTBALL_PROGRESS=0`` turns bars off, ``=1`` forces terminal
behaviour. ``say`` prints a line without breaking a bar that is on screen (``tqdm.write``);
use it instead of ``print`` while a bar runs.
"""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Iterable
from typing import Any, TextIO

#: Seconds between progress lines when output is not a terminal.
LOG_REFRESH_SECONDS = 5.0


class LineWriter:
    """A file wrapper for bars in logs: each redraw (``\\r...``) becomes one line, at most one
    every ``interval`` seconds (``set_postfix`` redraws at every call, whatever tqdm's
    ``mininterval``); the last redraw before the bar's closing newline is always kept. The
    blank redraws tqdm uses to clear a bar, and its cursor moves (stacked bars), are dropped."""

    def __init__(self, stream: TextIO, interval: float = LOG_REFRESH_SECONDS):
        self.stream = stream
        self.interval = interval
        self._last: float | None = None
        self._pending: str | None = None

    def write(self, text: str) -> int:
        line = text.replace("\r", "").replace("\x1b[A", "").strip()
        now = time.monotonic()
        if line:
            if self._last is None or now - self._last >= self.interval:
                self._emit(line, now)
            else:
                self._pending = line
        elif "\n" in text and self._pending is not None:  # the bar closes: its final state
            self._emit(self._pending, now)
        return len(text)

    def _emit(self, line: str, now: float) -> None:
        self.stream.write(line + "\n")
        self._last, self._pending = now, None

    def flush(self) -> None:
        self.stream.flush()


def _is_terminal(stream: Any) -> bool:
    isatty = getattr(stream, "isatty", None)
    return bool(isatty and isatty())


def progress(iterable: Iterable | None = None, **kwargs: Any):
    """``tqdm(iterable, **kwargs)`` with terminal-aware defaults (see the module docstring)."""
    from tqdm.auto import tqdm

    setting = os.environ.get("HUMANOID_FOOTBALL_PROGRESS")
    stream = kwargs.get("file") or sys.stderr
    if setting == "0":
        kwargs.setdefault("disable", True)
    elif setting != "1" and not _is_terminal(stream):
        kwargs["file"] = LineWriter(stream)
        kwargs.setdefault("mininterval", LOG_REFRESH_SECONDS)
        kwargs.setdefault("maxinterval", LOG_REFRESH_SECONDS)
        kwargs.setdefault("ncols", 100)
    kwargs.setdefault("dynamic_ncols", "ncols" not in kwargs)
    return tqdm(iterable, **kwargs)


def say(message: str) -> None:
    """Prints ``message`` as a line of standard output, above any progress bar on screen."""
    from tqdm.auto import tqdm

    tqdm.write(message, file=sys.stdout)
    sys.stdout.flush()  # keeps the order of messages and bar lines in a shared log
