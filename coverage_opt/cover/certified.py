"""The ``certified`` cover mode: complete, centres moved into Ω, redundant disks pruned.

Start from the paper's ``n m`` pattern in the minimum-area rectangle and keep every disk that
meets Ω (not only the centres inside): these cover Ω because the pattern covers the rectangle.
Centres outside Ω are then, by default (``outside="project"``), *moved into Ω* so patrol
waypoints stay reachable: each moved disk must still cover its own Voronoi piece
``cell_i ∩ Ω`` (checked exactly on the piece's vertices), so the cover stays complete; where no
point of Ω can do that (non-convex Ω), the piece is split or a disk is added at the
certificate's witness. ``outside="allow"`` keeps them where they are. With ``inset=d > 0``
the centres are kept at least ``d`` inside Ω instead (moved into the eroded region ``Ω ⊖ D(d)``, see
:class:`InsetTarget`), so that a car-like robot driving through them can stay inside Ω; the disks
must still cover all of Ω, and the certificate proves it. Finally redundant disks
are removed in rounds (see :func:`prune`) while an exact local certificate proves the remaining
disks still cover Ω. The result is complete by construction and by the final certificate.

It returns the same :class:`~coverage_opt.cover.disk_cover.DiskCover` as the ``paper`` mode,
with a certificate that is always recomputed from the final centres (never assumed). The ``min``
mode (:mod:`coverage_opt.cover.minimal`) reuses :func:`prune`, :func:`repair` and the certified
cover as an upper bound.
"""

from __future__ import annotations

import math
import time
from typing import Any, Literal

import numpy as np
import shapely
from scipy.spatial import cKDTree

from coverage_opt.cover.certificate import COMPLETE_RTOL, certify, coverage_radius, region_cells
from coverage_opt.cover.disk_cover import DiskCover
from coverage_opt.cover.geometry import OrientedRect, min_area_rectangle
from coverage_opt.cover.lattice import MAX_LATTICE_POINTS, NOT_ON_LATTICE
from coverage_opt.cover.paper import paper_lattice, paper_pattern
from coverage_opt.cover.region import Region
from coverage_opt.errors import InvalidParameterError
from coverage_opt.types import FloatArray, IntArray
from coverage_opt.validate import nonnegative

__all__ = [
    "Outside",
    "InsetTarget",
    "check_outside",
    "polygonal",
    "prune",
    "move_inside",
    "repair",
    "cover_certified",
]

Outside = Literal["project", "allow"]


def check_outside(outside: str) -> None:
    """Raise unless ``outside`` is ``"project"`` or ``"allow"``."""
    if outside not in ("project", "allow"):
        raise InvalidParameterError(f"outside must be 'project' or 'allow', got {outside!r}")


def polygonal(geom: Any) -> Any:
    """The polygonal part of a geometry (drops points and lines), or None if empty."""
    if geom is None or geom.is_empty:
        return None
    parts = [g for g in shapely.get_parts(geom) if g.geom_type == "Polygon" and g.area > 0]
    if not parts:
        return None
    return parts[0] if len(parts) == 1 else shapely.MultiPolygon(parts)


def _vertices(geom: Any) -> FloatArray:
    return shapely.get_coordinates(shapely.get_rings(shapely.get_parts(geom)))


class InsetTarget:
    """Where moved centres may go: the points of Ω at least ``inset`` from its boundary.

    The eroded region ``Ω ⊖ D(inset)`` is shapely's negative buffer of the polygon (round
    joins, ``quad_segs = 16``: around reflex vertices the arcs are inscribed chords, so a point
    there may be closer to ∂Ω than ``inset`` by at most ``inset (1 - cos(pi/64))``, 0.12 %). It
    may be empty or have several parts (necks narrower than ``2 inset`` vanish). The methods
    are the two :class:`~coverage_opt.cover.region.Region` queries the mover needs.

    Parameters
    ----------
    region : Region
    inset : float
        Distance [m], ``> 0``.
    """

    def __init__(self, region: Region, inset: float) -> None:
        self.region = region
        self.inset = float(inset)
        eroded = region.polygon.buffer(-self.inset, quad_segs=16)
        self.polygon = polygonal(eroded)
        if self.polygon is not None:
            shapely.prepare(self.polygon)

    @property
    def is_empty(self) -> bool:
        """Whether no point of Ω is ``inset`` away from its boundary."""
        return self.polygon is None

    def contains(self, points: Any) -> np.ndarray:
        """Whether each point ``(k, 2)`` lies in the eroded region (closed)."""
        pts = np.asarray(points, dtype=float).reshape(-1, 2)
        if self.polygon is None:
            return np.zeros(len(pts), dtype=bool)
        return shapely.intersects_xy(self.polygon, pts[:, 0], pts[:, 1])

    def nearest_points(self, points: Any) -> FloatArray:
        """The nearest point of the eroded region to each point, shape ``(k, 2)`` [m].

        Rounding may leave a projected point outside the eroded set by ~1e-15 m; it is then
        still ``inset`` inside Ω up to that rounding. An empty eroded region gives the nearest
        points of Ω itself.
        """
        pts = np.asarray(points, dtype=float).reshape(-1, 2)
        if self.polygon is None:
            return self.region.nearest_points(pts)
        out = pts.copy()
        outside = ~self.contains(pts)
        if np.any(outside):
            lines = shapely.shortest_line(self.polygon, shapely.points(pts[outside]))
            out[outside] = shapely.get_coordinates(lines).reshape(-1, 2, 2)[:, 0, :]
        return out


# ---------------------------------------------------------------------- pruning
def prune(
    region: Region, centers: FloatArray, lattice: IntArray, radius: float
) -> tuple[FloatArray, IntArray, int]:
    """Remove redundant disks from a complete cover while it provably stays complete.

    In each round the Voronoi pieces ``S_i = cell_i ∩ Ω`` of the current centres are computed.
    Removing disk ``i`` can only uncover points of ``S_i`` (elsewhere the nearest centre is
    unchanged), so disk ``i`` is redundant iff the exact coverage radius of ``S_i`` by the other
    centres is ``<= R_c``. Disks are tried in increasing order of ``area(S_i)`` (least useful
    first); a round removes a set of redundant disks pairwise farther than ``2 R_c`` apart (their
    pieces lie within ``R_c`` of their centres, so no removed disk helped cover another's piece)
    and the rounds stop when none is redundant. A cheap necessary test (the point of ``S_i``
    nearest ``p_i`` and the vertices of ``S_i`` must be covered by another disk) screens the
    candidates first.

    Parameters
    ----------
    region : Region
    centers : (N, 2) ndarray
        Distinct centres of a cover that is complete [m].
    lattice : (N, 2) int ndarray
        Their lattice indices (carried along).
    radius : float
        R_c [m].

    Returns
    -------
    centers, lattice, removed
        The kept centres and indices, and how many disks were removed.
    """
    centers = np.asarray(centers, dtype=float)
    lattice = np.asarray(lattice, dtype=np.int64)
    limit = radius * (1.0 + COMPLETE_RTOL)
    removed_total = 0
    while len(centers) > 1:
        cells = region_cells(region, centers)
        tree = cKDTree(centers)
        pieces = [polygonal(c) for c in cells]
        areas = np.array([0.0 if p is None else p.area for p in pieces])
        order = np.argsort(areas, kind="stable")
        chosen: list[int] = []
        for i in order:
            p = centers[i]
            if chosen and np.min(np.hypot(*(centers[chosen] - p).T)) <= 2.0 * radius:
                continue
            piece = pieces[i]
            if piece is not None and not _redundant(piece, i, centers, tree, radius, limit):
                continue
            chosen.append(int(i))
        if not chosen:
            break
        keep = np.ones(len(centers), dtype=bool)
        keep[chosen] = False
        centers, lattice = centers[keep], lattice[keep]
        removed_total += len(chosen)
    return centers, lattice, removed_total


def _redundant(
    piece: Any, i: int, centers: FloatArray, tree: cKDTree, radius: float, limit: float
) -> bool:
    """Whether the disks other than ``i`` cover the piece ``S_i`` (exact local certificate)."""
    p = centers[i]
    others = [j for j in tree.query_ball_point(p, 2.0 * radius * (1 + 1e-9)) if j != i]
    if not others:
        return False
    oc = centers[others]
    probe = shapely.get_coordinates(shapely.shortest_line(piece, shapely.Point(p)))[:1]
    pts = np.concatenate([probe, _vertices(piece)])
    d = np.min(np.hypot(*(pts[:, None, :] - oc[None, :, :]).transpose(2, 0, 1)), axis=1)
    if np.max(d) > limit:
        return False
    rad, _ = coverage_radius(piece, oc)
    return rad <= limit


# ---------------------------------------------------------------------- moving centres into Ω
def move_inside(
    region: Region,
    centers: FloatArray,
    lattice: IntArray,
    radius: float,
    target: InsetTarget | None = None,
) -> tuple[FloatArray, IntArray, dict[str, int]]:
    """Move the centres outside Ω into Ω, keeping a complete cover complete.

    With ``target`` (an :class:`InsetTarget`) every centre outside the *eroded* region is moved
    into it instead, by the same rules with the eroded region in place of Ω (the pieces
    ``S_i`` are still those of Ω: the disks must cover all of Ω).

    For a centre ``p_i`` outside Ω with Voronoi piece ``S_i = cell_i ∩ Ω`` (the points it is
    responsible for), the new centre ``c`` must lie in Ω and satisfy ``||c - v|| <= R_c`` for
    every vertex ``v`` of ``S_i`` (then the disk covers the polygon ``S_i``, its convex hull
    being inside the disk). Tried in order: the nearest point of Ω to ``p_i`` (always works for
    convex Ω, projection onto a convex set being non-expansive); the point nearest ``p_i`` of
    ``Ω ∩ ⋂_v D(v, R_c)`` (disks replaced by inscribed polygons, so the point is feasible); the
    nearest point of Ω if, with the neighbouring disks as placed so far, it covers ``S_i``
    (exact local certificate; a later move of a neighbour can undo this, which the caller's
    global certificate and repair catch); otherwise each connected piece of ``S_i`` gets its own
    centre. A centre whose piece is empty is dropped.

    Returns
    -------
    centers, lattice, stats
        New arrays (moved and split centres get lattice index ``(-1, -1)``) and counts
        ``moved``, ``split``, ``dropped``, ``unresolved``.
    """
    centers = np.asarray(centers, dtype=float)
    lattice = np.asarray(lattice, dtype=np.int64)
    goal: Region | InsetTarget = region if target is None else target
    outside = ~goal.contains(centers)
    stats = {"moved": 0, "split": 0, "dropped": 0, "unresolved": 0}
    if not np.any(outside):
        return centers, lattice, stats
    cells = region_cells(region, centers)
    current = centers.copy()  # positions as moves happen (outside ones not yet processed)
    alive = np.ones(len(centers), dtype=bool)
    extra_c: list[FloatArray] = []
    new_l = lattice.copy()
    limit = radius * (1.0 + 1e-10)  # hex-lattice pieces have vertices at exactly R_c
    tree = cKDTree(centers)
    for i in np.nonzero(outside)[0]:
        piece = polygonal(cells[i])
        if piece is None:
            stats["dropped"] += 1
            alive[i] = False
            continue
        c = _covering_point(goal, piece, centers[i], limit)
        if c is None:
            # the nearest point of Ω, if it covers the piece together with the other disks
            near = goal.nearest_points(centers[i][None, :])[0]
            others = [j for j in tree.query_ball_point(centers[i], 3.0 * radius)
                      if j != i and alive[j]]
            pool = np.concatenate([near[None, :], current[others], *[e[None] for e in extra_c]])
            if coverage_radius(piece, pool)[0] <= limit:
                c = near
        if c is not None:
            current[i] = c
            new_l[i] = (NOT_ON_LATTICE, NOT_ON_LATTICE)
            stats["moved"] += 1
            continue
        stats["split"] += 1
        alive[i] = False
        for part in shapely.get_parts(piece):
            c = _covering_point(goal, part, centers[i], limit)
            if c is None:
                # best effort (nearest point to the part's centroid); the caller repairs
                c = goal.nearest_points(np.asarray(part.centroid.coords))[0]
                stats["unresolved"] += 1
            extra_c.append(c)
    out_c = np.concatenate([current[alive], np.asarray(extra_c).reshape(-1, 2)])
    out_l = np.concatenate([new_l[alive], np.full((len(extra_c), 2), NOT_ON_LATTICE)])
    out_c, idx = np.unique(out_c, axis=0, return_index=True)
    return out_c, out_l[idx], stats


def _covering_point(
    region: Region | InsetTarget, piece: Any, p: FloatArray, limit: float
) -> FloatArray | None:
    """A point of Ω (or of the eroded region) within ``limit`` of every vertex of ``piece``,
    as near ``p`` as found."""
    verts = _vertices(piece)
    c = region.nearest_points(p[None, :])[0]
    if np.max(np.hypot(*(verts - c).T)) <= limit:
        return c
    if region.polygon is None:  # an empty eroded region
        return None
    # Ω ∩ intersection of the vertex disks (inscribed polygons: a feasible point stays feasible)
    uniq = np.unique(verts, axis=0)
    disks = shapely.buffer(shapely.points(uniq), limit * math.cos(math.pi / 256), quad_segs=64)
    feasible = shapely.intersection_all(np.append(disks, region.polygon))
    if feasible.is_empty or feasible.area <= 0:
        return None
    q = shapely.get_coordinates(shapely.shortest_line(feasible, shapely.Point(p)))[0]
    if region.contains(q[None, :])[0] and np.max(np.hypot(*(verts - q).T)) <= limit:
        return q
    q = np.asarray(feasible.representative_point().coords[0])
    if region.contains(q[None, :])[0] and np.max(np.hypot(*(verts - q).T)) <= limit:
        return q
    return None  # pragma: no cover - representative points are interior


def repair(
    region: Region,
    centers: FloatArray,
    lattice: IntArray,
    radius: float,
    max_added: int,
    target: InsetTarget | None = None,
) -> tuple[FloatArray, IntArray, int]:
    """Add centres at the certificate's witness until the cover is complete (all in Ω).

    With ``target`` the new centre is the witness's nearest point of the eroded region when
    that covers the witness, otherwise the nearest point of Ω (a centre closer to ∂Ω than the
    inset: the cover's ``info["inset_short"]`` counts them).
    """
    added = 0
    while True:
        cert = certify(region, centers, radius, area=False)
        if cert.complete:
            return centers, lattice, added
        if added >= max_added:
            return centers, lattice, added
        w = region.nearest_points(cert.witness[None, :])
        if target is not None:
            wi = target.nearest_points(cert.witness[None, :])
            if float(np.hypot(*(wi[0] - cert.witness))) <= radius:
                w = wi
        centers = np.concatenate([centers, w])
        lattice = np.concatenate([lattice, [[NOT_ON_LATTICE, NOT_ON_LATTICE]]])
        added += 1


# ---------------------------------------------------------------------- certified
def cover_certified(
    region: Region,
    radius: float,
    *,
    rect: OrientedRect | None = None,
    outside: Outside = "project",
    prune_disks: bool = True,
    max_points: int = MAX_LATTICE_POINTS,
    inset: float = 0.0,
) -> DiskCover:
    """The ``certified`` mode: a complete cover from the paper's pattern, pruned.

    Parameters
    ----------
    region : Region
    radius : float
        R_c [m].
    rect : OrientedRect, optional
        Rectangle of the pattern (default: the minimum-area rectangle).
    outside : {"project", "allow"}
        Move kept centres outside Ω into Ω (default; see :func:`move_inside`) or allow them.
    prune_disks : bool
        Remove redundant disks (:func:`prune`).
    max_points : int
        Largest ``n m`` of the pattern (:data:`~coverage_opt.cover.lattice.MAX_LATTICE_POINTS`).
    inset : float
        Keep the centres at least this far inside Ω [m] (``outside="project"`` only; default 0:
        centres may lie on ∂Ω). Centres closer to ∂Ω are moved into the eroded region
        (:class:`InsetTarget`); where it cannot cover a piece of Ω (necks narrower than
        ``2 inset``), a centre nearer ∂Ω is used and counted in ``info["inset_short"]``. The
        disks cover all of Ω either way (certificate).

    Returns
    -------
    DiskCover
        ``mode="certified"``; ``info`` holds ``lattice_count`` (n m), ``intersecting`` (disks
        meeting Ω), ``moved``/``split``/``dropped``/``repaired``, ``pruned``, ``inset`` [m] and
        ``inset_short`` (centres closer than ``inset`` to ∂Ω, boundary distance below
        ``inset`` by more than 0.2 %).

    Examples
    --------
    >>> tri = Region.from_vertices([[0, 0], [9, 0.5], [4, 3.7]])
    >>> c = cover_certified(tri, 1.0)
    >>> c.complete, bool(tri.contains(c.centers).all()), c.count <= c.info["intersecting"]
    (True, True, True)
    """
    check_outside(outside)
    inset = nonnegative(inset, "inset", unit="m")
    if inset > 0.0 and outside != "project":
        raise InvalidParameterError(
            f"inset = {inset:g} m needs outside='project' (centres moved inside), got "
            f"outside={outside!r}"
        )
    target = InsetTarget(region, inset) if inset > 0.0 else None
    t0 = time.perf_counter()
    if rect is None:
        rect = min_area_rectangle(region)
    pattern = paper_pattern(rect.width, rect.height, radius, max_points=max_points)
    centers = rect.to_world(pattern.centers)
    lattice = pattern.lattice
    meets = region.distance(centers) <= radius * (1.0 + 1e-12)
    centers, lattice = centers[meets], lattice[meets]
    info: dict[str, Any] = {
        "outside": outside,
        "lattice_count": pattern.n * pattern.m,
        "intersecting": int(len(centers)),
    }
    centers, lattice, info["pruned"], stats, info["repaired"] = _complete_and_prune(
        region, centers, lattice, radius, outside, prune_disks, target
    )
    info.update(stats)
    info["inset"] = inset
    if inset > 0:
        short = int(np.count_nonzero(region.distance_to_boundary(centers) < inset * (1.0 - 2e-3)))
    else:
        short = 0
    info["inset_short"] = short
    cert = certify(region, centers, radius)
    info["seconds"] = time.perf_counter() - t0
    return DiskCover(
        region, radius, centers, lattice, rect, "certified", cert, pattern.n, pattern.m,
        paper_lattice(radius, rect), info,
    )


def _complete_and_prune(
    region: Region,
    centers: FloatArray,
    lattice: IntArray,
    radius: float,
    outside: str,
    prune_disks: bool,
    target: InsetTarget | None = None,
) -> tuple[FloatArray, IntArray, int, dict[str, int], int]:
    """Prune a complete cover, move outside centres into Ω (or the eroded ``target``,
    re-certified), prune again."""
    pruned = 0
    if prune_disks:
        centers, lattice, pruned = prune(region, centers, lattice, radius)
    stats = {"moved": 0, "split": 0, "dropped": 0, "unresolved": 0}
    repaired = 0
    if outside == "project":
        centers, lattice, stats = move_inside(region, centers, lattice, radius, target)
        centers, lattice, repaired = repair(
            region, centers, lattice, radius, len(centers) + 10, target
        )
        if prune_disks and (stats["moved"] or repaired):
            centers, lattice, more = prune(region, centers, lattice, radius)
            pruned += more
    return centers, lattice, pruned, stats, repaired
