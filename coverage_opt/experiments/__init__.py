"""Experiments: the run-spec expander and parallel runner, run kinds, and the PDF report.

In: an experiment TOML (a single scenario, or sweeps of scenarios x solvers x seeds). Out: one
JSON line per finished run in ``OUT/<name>.jsonl`` (bulky data in ``OUT/artifacts/``), and
``report.pdf`` built from those records only.

* :mod:`.paths` -- ``builtin:NAME`` (package data) and relative paths of experiment and scenario
  files (:func:`~.paths.resolve_path`).
* :mod:`.spec` -- an experiment TOML expands to :class:`~.spec.RunSpec` values with stable ids
  (:func:`~.spec.load_experiment`).
* :mod:`.records` -- the JSON-lines records file: read, repair a torn last line, append, lock.
* :mod:`.runner` -- :func:`~.runner.run_experiment` runs the specs over processes and appends
  one JSON line per finished run, resuming where a killed run stopped.
* :mod:`.executors` -- where the runs are computed: the local process pool or a Dask cluster
  (:func:`~.executors.map_unordered`; ``--executor`` / ``--scheduler``).
* :mod:`.kinds` -- the registry of run kinds (what one run computes).
* :mod:`.stage_runs` -- the built-in run kinds: thin adapters from a run spec to the stages.
* :mod:`.comparison` -- the solver comparison suite (issue 6): cases, records, summary.
* :mod:`.meta` -- the environment block of every record (package versions, host).
* :mod:`.progress` -- the progress bar of the runner.
* :mod:`.report` -- builds ``report.pdf`` from recorded results only.
* :mod:`.sections` -- the report's section builders of the pipeline stages.
* :mod:`.pages` -- page helpers of the report (text pages, paginated tables).

This package is library code: the experiment *definitions* are TOML data files (top-level
``experiments/`` folder, and the built-in defaults under ``coverage_opt/data/``).
"""

from __future__ import annotations

from coverage_opt.experiments.executors import EXECUTORS, TaskOutcome, map_unordered
from coverage_opt.experiments.kinds import KINDS, check_kind, resolve_kind
from coverage_opt.experiments.paths import BUILTIN_PREFIX, resolve_path
from coverage_opt.experiments.records import (
    SCHEMA_VERSION,
    RecordsError,
    read_records,
    recorded_ids,
    records_path,
)
from coverage_opt.experiments.report import ReportResult, build_report
from coverage_opt.experiments.runner import RunSummary, execute, run_experiment, summary_line
from coverage_opt.experiments.spec import (
    Experiment,
    RunSpec,
    expand_experiment,
    load_experiment,
    make_run_id,
)

__all__ = [
    "BUILTIN_PREFIX",
    "EXECUTORS",
    "KINDS",
    "SCHEMA_VERSION",
    "Experiment",
    "RecordsError",
    "ReportResult",
    "RunSpec",
    "RunSummary",
    "TaskOutcome",
    "build_report",
    "check_kind",
    "execute",
    "expand_experiment",
    "load_experiment",
    "make_run_id",
    "map_unordered",
    "read_records",
    "recorded_ids",
    "records_path",
    "resolve_kind",
    "resolve_path",
    "run_experiment",
    "summary_line",
]
