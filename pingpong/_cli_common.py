"""What every ``pingpong`` subcommand's arguments share: the integer type, SCENARIO and --count.

Standard library only, so that the arguments are parsed before Drake is loaded; the lowest of
the command line's modules (``_cli_sweep``, ``_cli_rally``, ``_cli_place`` and ``_cli_args``
import it).
"""

from __future__ import annotations

import argparse
from collections.abc import Callable

from pingpong._names import METHOD_NAMES

__all__ = ["add_scenario_args", "integer"]


def integer(low: int, high: int = 2**63, word: str = "") -> Callable[[str], int | None]:
    """An argparse type: an integer in [low, high], or ``word`` (None) when given."""
    def parse(text: str) -> int | None:
        if word and text.strip().lower() == word:
            return None
        if not text.strip().isdigit() or not low <= int(text) <= high:
            want = f"an integer >= {low}" if high == 2**63 else f"an integer in [{low}, {high}]"
            raise argparse.ArgumentTypeError(f"must be {want}{f' or {word!r}' if word else ''}"
                                             f", got {text!r}")
        return int(text)

    return parse


def add_scenario_args(p: argparse.ArgumentParser, default: str | None, count: str,
                      method: bool = True) -> None:
    """SCENARIO, --scenario-file, --scenario-name, --count and (``method``) --method.

    Args:
        p: The subcommand's parser.
        default: SCENARIO's default (None: SCENARIO is required).
        count: What --count means for this subcommand (the end of its help text).
        method: Whether to add ``--method`` (the strike method replacing the scenario's).
    """
    p.add_argument("scenario", nargs="?" if default else None, default=default,
                   help="scenario name, or a YAML file of named scenarios"
                        + (f" (default: {default})" if default else ""))
    p.add_argument("--scenario-file", "--scenario_file", dest="scenario_file",
                   help="YAML file of named scenarios (default: the shipped strike.yaml)")
    p.add_argument("--scenario-name", "--scenario_name", dest="scenario_name",
                   help="scenario inside a YAML file (default: the first)")
    p.add_argument("--count", type=integer(1, word="all"), metavar="N|all",
                   help=f"number of balls, a positive integer, or 'all': {count}")
    if method:
        p.add_argument("--method", choices=METHOD_NAMES,
                       help="strike method (replaces the scenario's)")
