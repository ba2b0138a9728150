"""Solver suite (issue 8, item 2): per-re-plan time ratios of interval, ipopt and socp."""

from __future__ import annotations

REQUIRES: tuple[str, ...] = ("coverage_opt.trajectory",)
