"""The value type of the cover stage: :class:`DiskCover`, disks of radius R_c covering a region.

Every cover mode (:func:`~coverage_opt.cover.modes.cover_region`) returns one: the centres, their
lattice indices on a :class:`~coverage_opt.cover.lattice.HexLattice`, the rectangle the pattern was
laid in, the mode, and a :class:`~coverage_opt.cover.certificate.CoverageCertificate` computed from
the final centres (never assumed).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from coverage_opt.cover.certificate import CoverageCertificate
from coverage_opt.cover.geometry import OrientedRect
from coverage_opt.cover.lattice import NOT_ON_LATTICE, HexLattice
from coverage_opt.cover.region import Region
from coverage_opt.types import FloatArray, IntArray

__all__ = ["DiskCover"]


@dataclass(frozen=True, slots=True, eq=False)
class DiskCover:
    """A disk cover of a region, with its certificate.

    Attributes
    ----------
    region : Region
        The covered region Ω.
    radius : float
        Disk radius R_c [m].
    centers : (N, 2) ndarray
        Disk centres [m] in the region's coordinates.
    lattice : (N, 2) int ndarray
        1-based lattice index ``(l, k)`` (column, row) of each centre on :attr:`hex_lattice`
        (eq. (3)); ``(-1, -1)`` for a centre that is not a lattice point (an added vertex or a
        moved centre).
    rect : OrientedRect
        The minimum-area rectangle (or the given rectangle W) the pattern was laid in.
    mode : str
        ``"paper"``, ``"certified"`` or ``"min"``.
    certificate : CoverageCertificate
        The exact coverage check of ``centers`` against Ω (always computed, never assumed).
    n, m : int
        Disks per column (eq. (4)) and columns (eq. (5)) of the pattern's rectangle, in the
        orientation actually used.
    hex_lattice : HexLattice
        The lattice the indices refer to (origin = point ``(1, 1)``, column direction, R_c);
        :func:`~coverage_opt.cover.lattice.lattice_neighbors` gives the six neighbours of an index.
    info : dict
        Mode details (options, counts before pruning, solver status, timings [s]).
    """

    region: Region
    radius: float
    centers: FloatArray
    lattice: IntArray
    rect: OrientedRect
    mode: str
    certificate: CoverageCertificate
    n: int
    m: int
    hex_lattice: HexLattice
    info: Mapping[str, Any] = field(default_factory=dict)

    @property
    def count(self) -> int:
        """Number of disks N."""
        return int(len(self.centers))

    @property
    def complete(self) -> bool:
        """Whether the certificate proves the disks cover Ω."""
        return self.certificate.complete

    @property
    def on_lattice(self) -> np.ndarray:
        """Boolean mask of the centres that are lattice points, shape (N,)."""
        return self.lattice[:, 0] != NOT_ON_LATTICE

    def index_of(self) -> dict[tuple[int, int], int]:
        """Map lattice index ``(l, k)`` -> row of :attr:`centers`, for lattice points only."""
        return {
            (int(c), int(k)): i
            for i, (c, k) in enumerate(self.lattice)
            if c != NOT_ON_LATTICE
        }

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary (the ``coverage-opt cover --json`` object)."""
        cert = self.certificate
        return {
            "mode": self.mode,
            "radius": self.radius,
            "n": self.n,
            "m": self.m,
            "count": self.count,
            "centers": self.centers.tolist(),
            "lattice": self.lattice.tolist(),
            "coverage_radius": cert.coverage_radius,
            "witness": cert.witness.tolist(),
            "uncovered_area": cert.uncovered_area,
            "complete": cert.complete,
            "rectangle": self.rect.to_dict(),
            "lattice_frame": {
                "origin": list(self.hex_lattice.origin),
                "angle": self.hex_lattice.angle,
            },
            "region_area": self.region.area,
            "convex": self.region.is_convex,
            "info": dict(self.info),
        }
