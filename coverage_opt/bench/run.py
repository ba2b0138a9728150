"""Run the benchmark suites and assemble one result document.

A suite is a module of :mod:`coverage_opt.bench` with

* ``REQUIRES``: tuple of module names the suite measures (``coverage_opt.cover.modes``, ...);
* ``run(profile: str, **options) -> dict`` returning ``{"results": ..., "ratios": {name: float},
  "targets": [ {name, value, target, unit, met}, ... ]}``.

A suite whose required modules cannot be imported is recorded under ``skipped`` with the reason
(the stages land one by one; OMPL is optional) instead of failing the whole run.

Profiles: ``quick`` (what ``--check`` runs and the baseline was made from; a few minutes) and
``full`` (the numbers of ``docs/benchmarks.md``: up to 10^6 disks, the whole solver grid).
"""

from __future__ import annotations

import importlib
import time
from collections.abc import Callable, Iterable, Mapping
from typing import Any

from coverage_opt.errors import InvalidParameterError

__all__ = [
    "SUITES",
    "PROFILES",
    "SCHEMA",
    "run_suites",
    "suite_available",
    "merge_documents",
]

SUITES: tuple[str, ...] = ("scaling", "solvers", "limits", "throughput", "route", "fallback")
"""Suite names, in run order (each is ``coverage_opt.bench.<name>``)."""

PROFILES: tuple[str, ...] = ("quick", "full")

SCHEMA = "coverage_opt.bench/1"


def suite_available(name: str) -> tuple[bool, str]:
    """Whether suite ``name`` can run here, and why not.

    Returns
    -------
    (bool, str)
        ``(True, "")`` or ``(False, reason)`` naming the first module that fails to import.
    """
    module = importlib.import_module(f"coverage_opt.bench.{name}")
    for req in getattr(module, "REQUIRES", ()):
        try:
            importlib.import_module(req)
        except ImportError as exc:
            return False, f"{req} not importable ({exc})"
    return True, ""


def run_suites(
    names: Iterable[str] = SUITES,
    profile: str = "quick",
    options: Mapping[str, Mapping[str, Any]] | None = None,
    progress: Callable[[str], None] | None = None,
) -> dict[str, Any]:
    """Run suites and return the result document (plain JSON data).

    Parameters
    ----------
    names : iterable of str
        Suites to run (subset of :data:`SUITES`).
    profile : {"quick", "full"}
    options : mapping, optional
        Per-suite keyword options passed to its ``run``.
    progress : callable, optional
        Called with one-line progress messages.

    Returns
    -------
    dict
        ``schema``, ``profile``, ``machine``, ``suites`` (per-suite ``results``, ``elapsed_s``),
        ``ratios`` (flat name -> value, all suites), ``targets`` (list), ``skipped``
        (suite -> reason).

    Raises
    ------
    InvalidParameterError
        Unknown suite or profile.
    """
    names = list(names)
    unknown = [n for n in names if n not in SUITES]
    if unknown:
        raise InvalidParameterError(f"unknown bench suite(s) {unknown}; expected some of {SUITES}")
    if profile not in PROFILES:
        raise InvalidParameterError(f"profile must be one of {PROFILES}, got {profile!r}")
    from coverage_opt.bench.machine import describe_machine  # (not at import: the CLI parser
    # imports this module for SUITES, and describe_machine pulls in the experiments package)

    say = progress or (lambda _msg: None)
    doc: dict[str, Any] = {
        "schema": SCHEMA,
        "profile": profile,
        "machine": describe_machine(),
        "suites": {},
        "ratios": {},
        "targets": [],
        "skipped": {},
    }
    for name in names:
        ok, why = suite_available(name)
        if not ok:
            say(f"bench {name}: skipped: {why}")
            doc["skipped"][name] = why
            continue
        module = importlib.import_module(f"coverage_opt.bench.{name}")
        say(f"bench {name}: running ({profile})")
        start = time.perf_counter()
        out = module.run(profile, progress=say, **dict((options or {}).get(name, {})))
        elapsed = time.perf_counter() - start
        doc["suites"][name] = {"results": out["results"], "elapsed_s": elapsed}
        doc["ratios"].update(out.get("ratios", {}))
        doc["targets"].extend(dict(t, suite=name) for t in out.get("targets", []))
        for sub, why in out.get("skipped", {}).items():
            doc["skipped"][sub] = why
        say(f"bench {name}: done in {elapsed:.1f} s")
    return doc


def merge_documents(docs: list[dict[str, Any]]) -> dict[str, Any]:
    """Combine result documents of suites run separately (later documents win per suite).

    The machine description is the first document's; each suite keeps the machine it ran on
    under ``suites[name]["machine"]``. Profiles must agree.

    Raises
    ------
    InvalidParameterError
        Empty input or documents of different profiles.
    """
    if not docs:
        raise InvalidParameterError("merge_documents needs at least one result document")
    profiles = {d.get("profile") for d in docs}
    if len(profiles) != 1:
        raise InvalidParameterError(f"cannot merge results of different profiles: {profiles}")
    if len(docs) == 1:
        return docs[0]
    out: dict[str, Any] = {
        "schema": SCHEMA,
        "profile": docs[0]["profile"],
        "machine": docs[0]["machine"],
        "suites": {},
        "ratios": {},
        "targets": [],
        "skipped": {},
    }
    for doc in docs:
        for name, suite in doc.get("suites", {}).items():
            out["suites"][name] = dict(suite, machine=suite.get("machine", doc.get("machine")))
            prefix = f"{name}."
            out["ratios"] = {k: v for k, v in out["ratios"].items() if not k.startswith(prefix)}
            out["targets"] = [t for t in out["targets"] if t.get("suite") != name]
            out["skipped"] = {k: v for k, v in out["skipped"].items() if not k.startswith(name)}
        for key, value in doc.get("ratios", {}).items():
            out["ratios"][key] = value
        out["targets"].extend(doc.get("targets", []))
        out["skipped"].update(doc.get("skipped", {}))
    for name in out["suites"]:
        out["skipped"].pop(name, None)
    return out
