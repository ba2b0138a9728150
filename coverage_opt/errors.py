"""Exception hierarchy of coverage_opt.

Every error raised for caller misuse subclasses :class:`CoverageOptError` *and* a builtin
(usually :class:`ValueError`), so ``pytest.raises(ValueError, match=...)`` and
``except CoverageOptError`` both work. Solver outcomes (infeasible, iteration limit, backend
failure) are *statuses*, never exceptions.

The command line turns any :class:`CoverageOptError` into a one-line message and exit status 2.
"""

from __future__ import annotations

__all__ = [
    "CoverageOptError",
    "InvalidRegionError",
    "InvalidParameterError",
    "ScenarioError",
    "SingularityError",
    "UnknownSolverError",
    "SolverUnavailableError",
    "FileAccessError",
    "LimitError",
]


class CoverageOptError(Exception):
    """Base class of every error coverage_opt raises on purpose."""


class InvalidRegionError(CoverageOptError, ValueError):
    """A region (polygon, WKT, GeoJSON, curve) is malformed or unsupported."""


class InvalidParameterError(CoverageOptError, ValueError):
    """A numeric parameter is out of range (non-positive radius, non-finite value, ...)."""


class ScenarioError(CoverageOptError, ValueError):
    """A scenario or experiment file is malformed: unknown key, wrong type, missing value."""


class SingularityError(CoverageOptError, ValueError):
    """A state is outside the chained-form chart (|theta| or |phi| not below pi/2)."""


class UnknownSolverError(CoverageOptError, ValueError):
    """A solver name is not in the registry."""


class SolverUnavailableError(CoverageOptError, ImportError):
    """A solver's backend package cannot be imported."""


class FileAccessError(CoverageOptError, OSError):
    """A file cannot be read or written (missing, a directory, permission, name too long, no
    space, not UTF-8), or an output would overwrite an input; the message names the file."""


class LimitError(InvalidParameterError):
    """An input asks for more than a named limit allows (points, samples, runs, frames, ...),
    found before anything is allocated; the message names the limit and how to raise it."""
