"""The ``coverage-opt`` command line.

A thin argparse front: each subcommand lives in ``coverage_opt/commands/<name>.py`` and provides
``register(subparsers)``, which adds its parser and sets ``func`` (a callable taking the parsed
namespace and returning an exit status). Library code never parses arguments or prints.

One error path for every command (:func:`main`); no traceback reaches the user:

- a usage error (unknown option, missing argument) and any
  :class:`~coverage_opt.errors.CoverageOptError` (bad input, a limit exceeded, a file that cannot
  be read or written) print one line ``coverage-opt CMD: error: ...`` on stderr: exit status 2;
  so does any other :class:`OSError` reaching the top (``no space left on device``);
- Ctrl-C (SIGINT) prints ``coverage-opt CMD: interrupted``: exit status 130; SIGTERM prints
  ``terminated``: 143 (both unwind the command, so the runner stops its workers and removes its
  temporary files);
- a closed output pipe (``coverage-opt ... | head``) ends the program quietly: exit status 141,
  as for a program killed by SIGPIPE;
- anything else is a bug: one line ``internal error: ...`` and exit status 70 (set
  ``COVERAGE_OPT_TRACEBACK=1`` to see the traceback).
"""

from __future__ import annotations

import argparse
import importlib
import os
import signal
import sys
from collections.abc import Sequence
from types import FrameType
from typing import NoReturn

from coverage_opt import __version__
from coverage_opt.errors import CoverageOptError

__all__ = [
    "main",
    "build_parser",
    "COMMANDS",
    "EXIT_USAGE",
    "EXIT_INTERRUPTED",
    "EXIT_TERMINATED",
    "EXIT_PIPE",
    "EXIT_INTERNAL",
]

EXIT_USAGE = 2
"""Bad input: usage errors and every :class:`~coverage_opt.errors.CoverageOptError`."""
EXIT_INTERRUPTED = 130
"""SIGINT (Ctrl-C), as a shell reports a program killed by it (128 + 2)."""
EXIT_TERMINATED = 143
"""SIGTERM (128 + 15)."""
EXIT_PIPE = 141
"""The reader of stdout went away (128 + SIGPIPE)."""
EXIT_INTERNAL = 70
"""A bug (``EX_SOFTWARE``): an exception that is not a documented error."""


class _Parser(argparse.ArgumentParser):
    """An argument parser whose usage errors are one line (and a pointer to ``--help``)."""

    def error(self, message: str) -> NoReturn:
        text = " ".join(message.split())
        self.exit(EXIT_USAGE, f"{self.prog}: error: {text} (see {self.prog} --help)\n")


class _Terminated(BaseException):
    """SIGTERM, raised in the main thread so that the command unwinds (finally blocks run)."""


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
    parser = _Parser(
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


def _say(line: str) -> None:
    """Print one line on stderr (nothing if stderr itself is gone)."""
    try:
        print(line, file=sys.stderr, flush=True)
    except (OSError, ValueError):  # stderr closed: nowhere left to report
        return


def _quiet_stdout() -> None:
    """After a broken pipe: point stdout at /dev/null so the interpreter's final flush is quiet."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    except (OSError, ValueError, AttributeError):  # stdout is not a file (captured in tests)
        return


def _on_sigterm(signum: int, frame: FrameType | None) -> None:
    raise _Terminated()


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit status (see the module docstring)."""
    name = "coverage-opt"
    previous = None
    try:
        previous = signal.signal(signal.SIGTERM, _on_sigterm)
    except ValueError:  # not the main thread: leave SIGTERM alone
        previous = None
    try:
        parser = build_parser()
        try:
            args = parser.parse_args(argv)
        except SystemExit as exc:  # --help, --version, usage errors (printed already)
            code = exc.code
            return code if isinstance(code, int) else (0 if code is None else EXIT_USAGE)
        name = f"coverage-opt {args.command}"
        status = int(args.func(args) or 0)
        sys.stdout.flush()
        return status
    except CoverageOptError as exc:
        _say(f"{name}: error: {' '.join(str(exc).split())}")
        return EXIT_USAGE
    except KeyboardInterrupt:
        _say(f"{name}: interrupted")
        return EXIT_INTERRUPTED
    except _Terminated:
        _say(f"{name}: terminated")
        return EXIT_TERMINATED
    except BrokenPipeError:
        _quiet_stdout()
        return EXIT_PIPE
    except OSError as exc:
        from coverage_opt.fileio import os_reason

        where = f"{exc.filename}: " if exc.filename else ""
        _say(f"{name}: error: {where}{os_reason(exc)}")
        return EXIT_USAGE
    except Exception as exc:  # a bug: one line, the traceback on request
        if os.environ.get("COVERAGE_OPT_TRACEBACK"):
            import traceback

            traceback.print_exc()
        text = " ".join(str(exc).split())[:300]
        _say(
            f"{name}: internal error: {type(exc).__name__}: {text} (a bug; please report it, "
            "with COVERAGE_OPT_TRACEBACK=1 for the traceback)"
        )
        return EXIT_INTERNAL
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
