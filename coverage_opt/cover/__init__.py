"""Stage 1, the cover: region Ω -> disks of radius R_c that cover it, with a proof.

In: a :class:`~coverage_opt.cover.region.Region` (validated polygon, holes allowed) and the
sensing radius ``R_c`` [m]. Out: a :class:`DiskCover` (centres, lattice indices, the enclosing
minimum-area rectangle) carrying a :class:`CoverageCertificate` (exact coverage radius from the
Voronoi diagram of the centres), so completeness is always checked, never assumed.

Modules, from the bottom up:

* :mod:`~coverage_opt.cover.region` -- :class:`Region`, the validated polygon, and its loaders;
* :mod:`~coverage_opt.cover.geometry` -- convex hull and the minimum-area rectangle
  (:class:`OrientedRect`);
* :mod:`~coverage_opt.cover.certificate` -- the exact coverage check (:func:`certify`);
* :mod:`~coverage_opt.cover.lattice` -- the hexagonal lattice (:class:`HexLattice`) and the
  constants shared by the modes (``SQRT3``, :data:`MAX_LATTICE_POINTS`, ...);
* :mod:`~coverage_opt.cover.disk_cover` -- the value type :class:`DiskCover`;
* :mod:`~coverage_opt.cover.paper` -- the seed's pattern, eq. (3)-(5), and the ``paper`` mode;
* :mod:`~coverage_opt.cover.certified` -- the ``certified`` mode (move inside, prune);
* :mod:`~coverage_opt.cover.minimal` -- the ``min`` mode (lattice search, set-cover MILP);
* :mod:`~coverage_opt.cover.modes` -- the dispatch :func:`cover_region` over :data:`MODES`;
* :mod:`~coverage_opt.cover.tables` -- comparison tables of the modes;
* :mod:`~coverage_opt.cover.density` -- the Theorem 1 density experiment.
"""

from coverage_opt.cover.certificate import (
    COMPLETE_RTOL,
    CoverageCertificate,
    certify,
    coverage_radius,
)
from coverage_opt.cover.certified import cover_certified
from coverage_opt.cover.density import density_row, density_table
from coverage_opt.cover.disk_cover import DiskCover
from coverage_opt.cover.geometry import OrientedRect, convex_hull, min_area_rectangle
from coverage_opt.cover.lattice import (
    DENSITY_LIMIT,
    MAX_LATTICE_POINTS,
    HexLattice,
    lattice_neighbors,
)
from coverage_opt.cover.minimal import cover_min
from coverage_opt.cover.modes import MODE_SUMMARY, MODES, cover_region
from coverage_opt.cover.paper import (
    augment_with_vertices,
    cover_rectangle,
    paper_counts,
    paper_pattern,
    trimmed_pattern,
)
from coverage_opt.cover.region import Region, load_region, load_regions
from coverage_opt.cover.tables import cover_comparison, example_regions, square_table

__all__ = [
    "Region",
    "load_region",
    "load_regions",
    "OrientedRect",
    "convex_hull",
    "min_area_rectangle",
    "CoverageCertificate",
    "certify",
    "coverage_radius",
    "COMPLETE_RTOL",
    "HexLattice",
    "lattice_neighbors",
    "DENSITY_LIMIT",
    "MAX_LATTICE_POINTS",
    "DiskCover",
    "paper_counts",
    "paper_pattern",
    "trimmed_pattern",
    "cover_rectangle",
    "augment_with_vertices",
    "cover_certified",
    "cover_min",
    "MODES",
    "MODE_SUMMARY",
    "cover_region",
    "example_regions",
    "cover_comparison",
    "square_table",
    "density_row",
    "density_table",
]
