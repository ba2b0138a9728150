"""Limits suite (issue 8, item 3): Kershner density, patrol length bound, Dubins ratio of legs."""

from __future__ import annotations

REQUIRES: tuple[str, ...] = ("coverage_opt.region", "coverage_opt.cover", "coverage_opt.patrol")
