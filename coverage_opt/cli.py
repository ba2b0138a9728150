"""The ``coverage-opt`` command line.

A thin argparse front: each subcommand lives in ``coverage_opt/commands/<name>.py`` and provides
``register(subparsers)``, which adds its parser and sets ``func`` (a callable taking the parsed
namespace and returning an exit status). Library code never parses arguments or prints.

Any :class:`~coverage_opt.errors.CoverageOptError` (bad input) ends the program with a one-line
message on stderr and exit status 2, never a traceback.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

from coverage_opt import __version__
from coverage_opt.errors import CoverageOptError

__all__ = ["main", "build_parser", "COMMANDS"]

COMMANDS: tuple[str, ...] = (
    "cover",
    "density",
    "patrol",
    "segment",
    "simulate",
    "animate",
    "run",
    "report",
    "compare",
    "bench",
)
"""Names of the modules in :mod:`coverage_opt.commands`, in the order ``--help`` lists them."""


def build_parser() -> argparse.ArgumentParser:
    """Build the top-level parser with every registered subcommand."""
    parser = argparse.ArgumentParser(
        prog="coverage-opt",
        description="Coverage patrol planning for a car-like robot among moving obstacles.",
    )
    parser.add_argument("--version", action="version", version=f"coverage-opt {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name in COMMANDS:
        module = importlib.import_module(f"coverage_opt.commands.{name}")
        module.register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except CoverageOptError as exc:
        message = " ".join(str(exc).split())
        print(f"coverage-opt {args.command}: error: {message}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
