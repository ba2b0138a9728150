"""Subcommands of ``coverage-opt``: one module each, listed in :data:`coverage_opt.cli.COMMANDS`.

Each module defines ``register(subparsers) -> None``, which adds its parser and sets
``func(args) -> int``. Commands parse, call library functions, and print or write; they hold no
algorithm of their own. Shared helpers (JSON printing) live in :mod:`._util`.
"""
