"""Stage 1's mode dispatch: :func:`cover_region` covers a region in one of :data:`MODES`.

Modes of :func:`cover_region` (each returns a :class:`~coverage_opt.cover.disk_cover.DiskCover`
with a checked :class:`~coverage_opt.cover.certificate.CoverageCertificate`, recomputed from the
final centres, never assumed):

``paper``
    Steps 1-4 of Sec. III-A.3 (:func:`~coverage_opt.cover.paper.cover_paper`): rectangle,
    pattern, drop the centres outside Ω (switchable with ``drop_outside``), optional vertex
    augmentation (``augment_vertices``). Not always complete: the seed says so; the certificate
    tells.
``certified``, ``min``
    Complete by construction and by certificate (issue 3):
    :func:`~coverage_opt.cover.certified.cover_certified` and
    :func:`~coverage_opt.cover.minimal.cover_min`.

The dispatch sits above the modes: this module imports :mod:`~coverage_opt.cover.paper`,
:mod:`~coverage_opt.cover.certified` and :mod:`~coverage_opt.cover.minimal`, none of which
imports it.
"""

from __future__ import annotations

from typing import Any, Literal

from coverage_opt.cover.certified import cover_certified
from coverage_opt.cover.disk_cover import DiskCover
from coverage_opt.cover.geometry import OrientedRect, min_area_rectangle
from coverage_opt.cover.lattice import MAX_LATTICE_POINTS
from coverage_opt.cover.minimal import cover_min
from coverage_opt.cover.paper import cover_paper
from coverage_opt.cover.region import Region
from coverage_opt.errors import InvalidParameterError
from coverage_opt.validate import integer_at_least, positive

__all__ = ["MODES", "MODE_SUMMARY", "Mode", "cover_region"]

MODES: tuple[str, ...] = ("paper", "certified", "min")
"""The cover modes of :func:`cover_region` (the CLI's ``cover --mode`` and ``patrol --cover``)."""
MODE_SUMMARY: dict[str, str] = {
    "paper": "the seed's pattern, Steps 1-4; may be incomplete",
    "certified": "complete, centres moved into the region, pruned",
    "min": "complete, fewest disks we can prove over its candidates",
}
"""One-line description of each mode in :data:`MODES` (CLI help)."""
Mode = Literal["paper", "certified", "min"]


def cover_region(
    region: Region,
    radius: float,
    mode: Mode = "paper",
    *,
    drop_outside: bool = True,
    augment_vertices: bool = False,
    rect: OrientedRect | None = None,
    max_points: int = MAX_LATTICE_POINTS,
    **options: Any,
) -> DiskCover:
    """Cover a region with disks of radius R_c.

    Parameters
    ----------
    region : Region
        The region Ω (convex or not, holes allowed).
    radius : float
        Disk radius R_c [m].
    mode : {"paper", "certified", "min"}
        ``"paper"``: Sec. III-A.3 Steps 1-4 (see ``drop_outside``, ``augment_vertices``); may be
        incomplete. ``"certified"`` and ``"min"``: complete covers, see
        :func:`coverage_opt.cover.certified.cover_certified` and
        :func:`coverage_opt.cover.minimal.cover_min` for their options.
    drop_outside : bool
        ``paper`` mode, Step 4: drop the centres outside Ω (closed set). ``False`` keeps all
        ``n m`` disks of the rectangle.
    augment_vertices : bool
        ``paper`` mode, the optional step after Step 4: visit the vertices of Ω (exterior, then
        holes) in order and add each vertex farther than R_c from every centre kept so far.
    rect : OrientedRect, optional
        Use this rectangle instead of the minimum-area one (it must enclose Ω).
    max_points : int
        Largest number of lattice (and, for ``min``, witness) points any mode may allocate
        (:data:`~coverage_opt.cover.lattice.MAX_LATTICE_POINTS`); checked before allocating,
        larger requests raise :class:`~coverage_opt.errors.InvalidParameterError`.
    **options
        Options of the ``certified`` and ``min`` modes.

    Returns
    -------
    DiskCover

    Examples
    --------
    >>> sq = Region.from_vertices([[0, 0], [4, 0], [4, 4], [0, 4]])
    >>> c = cover_region(sq, 1.0)
    >>> c.count, c.n * c.m, c.complete  # Step 4 drops the centres outside the square
    (8, 9, False)
    >>> cover_region(sq, 1.0, drop_outside=False).complete
    True
    """
    radius = positive(radius, "radius", unit="m")
    max_points = integer_at_least(max_points, "max_points", 1)
    if not isinstance(region, Region):
        raise InvalidParameterError(f"region must be a Region, got {type(region).__name__}")
    if mode not in MODES:
        raise InvalidParameterError(f"unknown cover mode {mode!r}: expected one of {MODES}")
    if rect is None:
        rect = min_area_rectangle(region)
    if mode == "paper":
        if options:
            raise InvalidParameterError(
                f"unknown option(s) for mode 'paper': {sorted(options)}; expected drop_outside, "
                "augment_vertices, rect, max_points"
            )
        return cover_paper(region, radius, rect, drop_outside, augment_vertices, max_points)
    if mode == "min" and "inset" in options:
        raise InvalidParameterError(
            "inset is an option of the 'certified' cover mode only, got it with mode 'min'"
        )
    if mode == "certified":
        return cover_certified(
            region, radius, rect=rect, max_points=max_points, **options
        )
    return cover_min(region, radius, rect=rect, max_points=max_points, **options)
