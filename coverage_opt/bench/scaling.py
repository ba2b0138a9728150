"""Scaling suite (issue 8, item 1): cover + certificate and complete patrol for 10^3..10^6 disks."""

from __future__ import annotations

REQUIRES: tuple[str, ...] = ("coverage_opt.region", "coverage_opt.cover", "coverage_opt.patrol")
