"""Experiments: the run-spec expander and parallel runner, run kinds, and the PDF report.

* :mod:`.runner` -- an experiment TOML (a single scenario, or sweeps of scenarios x solvers x
  seeds) expands to :class:`~.runner.RunSpec` values with stable ids; :func:`~.runner.
  run_experiment` runs them over processes and appends one JSON line per finished run, resuming
  where a killed run stopped.
* :mod:`.kinds` -- the registry of run kinds (what one run computes).
* :mod:`.meta` -- the environment block of every record (package versions, host).
* :mod:`.report` -- builds ``report.pdf`` from recorded results only.

This package is library code: the experiment *definitions* are TOML data files (top-level
``experiments/`` folder, and the built-in defaults under ``coverage_opt/data/``).
"""

from __future__ import annotations
