"""Stage 1, the cover: region Ω -> disks of radius R_c that cover it, with a proof.

In: a :class:`~coverage_opt.cover.region.Region` (validated polygon, holes allowed) and the
sensing radius ``R_c`` [m]. Out: a :class:`DiskCover` (centres, lattice indices, the enclosing
minimum-area rectangle) carrying a :class:`CoverageCertificate` (exact coverage radius from the
Voronoi diagram of the centres), so completeness is always checked, never assumed.
"""
