"""What a command prints when it cannot go on: one line, not a traceback.

Every entry point (``python -m football_env``, ``baselines.*``, ``examples/``) runs its body in
``one_line_errors(command)``:

- a missing optional module (``MissingExtra``, or a bare ``ModuleNotFoundError`` of a module an
  extra provides) ends the program with the line naming the extra to install (exit status 1);
- bad input found while running, ``ValueError`` / ``FileNotFoundError`` / ``FileExistsError``
  (a file from someone else that is truncated, oversized or poisoned, a workdir that already
  holds a run, an option out of range: their messages name the file or option and what was
  expected), ends it with ``COMMAND: error: MESSAGE`` (exit status 2, argparse's).

Set ``HUMANOID_FOOTBALL_TRACEBACK=1`` to get the full traceback instead (for bug reports).
"""

from __future__ import annotations

import os
import sys
from collections.abc import Iterator
from contextlib import contextmanager

from baselines.common.extras import EXTRA_OF_MODULE, MissingExtra, missing_message

#: Set to 1 to see tracebacks instead of one-line errors.
TRACEBACK_VARIABLE = "HUMANOID_FOOTBALL_TRACEBACK"

#: Exceptions that report bad input (files, options), shown as one line.
INPUT_ERRORS = (ValueError, FileNotFoundError, FileExistsError)


@contextmanager
def one_line_errors(command: str) -> Iterator[None]:
    """Runs the block; a missing extra or bad input ends the program with one line naming
    ``command`` and the problem (module docstring)."""
    if os.environ.get(TRACEBACK_VARIABLE, "") not in ("", "0"):
        yield
        return
    try:
        yield
    except ModuleNotFoundError as error:
        top = (error.name or "").split(".")[0]
        if isinstance(error, MissingExtra):
            raise SystemExit(f"{command}: {error}") from None
        if top not in EXTRA_OF_MODULE:
            raise
        raise SystemExit(f"{command}: {missing_message(top)}") from None
    except INPUT_ERRORS as error:
        message = " ".join(str(error).split()) or type(error).__name__
        print(f"{command}: error: {message}", file=sys.stderr)
        raise SystemExit(2) from None
