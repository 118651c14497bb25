"""Shared command-line pieces of the package's ``python -m ...`` commands."""

from __future__ import annotations

import argparse
from typing import Any, NoReturn


class DefaultsHelpFormatter(argparse.ArgumentDefaultsHelpFormatter):
    """Shows every option's default, except for required options and None defaults (whose
    help says what happens)."""

    def _get_help_string(self, action: argparse.Action) -> str:
        if action.required or action.default is None or action.default is False:
            return action.help or ""
        return super()._get_help_string(action)


def match_policies(parser: argparse.ArgumentParser, env: Any, home: str, away: str,
                   seed: int) -> dict[str, Any]:
    """Both teams' policies (``football_env.policies.team_policies``: home seeded ``seed``, away
    ``seed + 1``); a spec that cannot play here (an unknown name, a bot on humanoids, a
    missing file or extra) is a usage error (``usage_error``)."""
    from football_env.policies import team_policies

    try:
        return {**team_policies(home, env, "home", seed=seed),
                **team_policies(away, env, "away", seed=seed + 1)}
    except (ValueError, FileNotFoundError, ModuleNotFoundError) as error:
        usage_error(parser, error)


def usage_error(parser: argparse.ArgumentParser, error: BaseException | str) -> NoReturn:
    """Ends the program as argparse does for a bad option, in one line ("PROG: error: ...",
    exit status 2), without the usage text: for values argparse itself cannot check."""
    parser.exit(2, f"{parser.prog}: error: {error}\n")
