"""Sound coverage certificate of a path: is every point of ``Omega`` within ``R_c`` of it?

Coverage is continuous along the path (eq. (1), corrected): a point ``q`` is covered by time
``t`` once ``min_{s <= t} |q - O(s)| <= R_c``. The path itself is known only through samples
``p_0, p_1, ...`` (executed states, or points of a planned curve): points it certainly passes.

**What is proved.** Let ``c_k = |p_{k+1} - p_k|``. Every point ``x`` of the chord
``[p_k, p_{k+1}]`` lies within ``c_k / 2`` of one of its ends, so the disk of radius
``R_c - c_k / 2`` about ``x`` lies in ``D(p_k, R_c) ∪ D(p_{k+1}, R_c)``. Hence

    buffer(chords, R_c - c / 2)  ⊆  ∪_k D(p_k, R_c)  ⊆  {q : dist(q, path) <= R_c},

for *any* curve through the samples (the chords are a device, never taken as path points).
The buffers are shapely polygons whose round parts are **inscribed** in the circles (vertices on
the circle, ``4 quad_segs`` per full turn), so they are subsets again. If the union of the
buffers *covers* ``Omega`` (GEOS ``covers``, an exact predicate on the given coordinates), every
point of ``Omega`` is within ``R_c`` of a sample, hence of the path: the region is covered. The
radius is reduced by ``1e-9 R_c`` more to absorb the rounding of the polygon vertices.

**What it costs.** The loss against the true path neighbourhood is at most ``c / 2`` (chord) plus
``R_c (1 - cos(pi / (4 quad_segs)))`` (polygon), e.g. 0.025 m + 0.003 m for samples 0.05 m apart
and ``R_c = 2.5 m``: a path whose ``R_c``-neighbourhood covers ``Omega`` with less slack than
that is reported as not covered (the test is conservative, never optimistic). This is the
"radius ``R_c - h/2``" rule for samples ``h`` apart, applied chord by chord.

The exact point certificate (:func:`coverage_opt.cover.certificate.coverage_radius`) gives the
same guarantee (samples ⊆ path) and the exact radius of the samples, but Qhull is slow on the
nearly collinear samples of straight lanes (11 s for 24 000 samples of a boustrophedon path);
the buffers take a fraction of a second and are built chunk by chunk, so the first covered sample
is found by bisection over unions of chunks (:func:`first_covered`).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import shapely
from numpy.typing import ArrayLike

from coverage_opt.errors import InvalidParameterError
from coverage_opt.types import FloatArray
from coverage_opt.validate import positive

__all__ = [
    "ROUNDING",
    "CHUNK",
    "QUAD_SEGS",
    "path_samples",
    "sample_buffer",
    "proved_region",
    "path_covers",
    "first_covered",
]

ROUNDING = 1e-9
"""Relative reduction of the radius that absorbs the rounding of buffer vertices."""
CHUNK = 256
"""Samples per buffer piece of :func:`first_covered`."""
QUAD_SEGS = 16
"""Segments per quarter circle of the buffers (inscribed polygons)."""


def _geometry(region: Any) -> Any:
    geom = getattr(region, "polygon", region)
    if not isinstance(geom, shapely.Polygon | shapely.MultiPolygon) or geom.is_empty:
        raise InvalidParameterError(
            f"region must be a Region or a shapely (Multi)Polygon, got {type(region).__name__}"
        )
    return geom


def path_samples(xy: ArrayLike) -> tuple[FloatArray, np.ndarray]:
    """Finite samples ``(K, 2)`` with consecutive duplicates dropped, and the kept indices."""
    pts = np.asarray(xy, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 2 or pts.shape[0] < 1:
        raise InvalidParameterError(f"path samples must have shape (K, 2), K >= 1, got {pts.shape}")
    if not np.all(np.isfinite(pts)):
        raise InvalidParameterError("path samples must be finite")
    keep = np.ones(pts.shape[0], dtype=bool)
    keep[1:] = np.any(np.diff(pts, axis=0) != 0.0, axis=1)
    idx = np.flatnonzero(keep)
    return pts[idx], idx


def sample_buffer(xy: FloatArray, radius: float, quad_segs: int = QUAD_SEGS) -> Any:
    """A polygon inside ``∪_k D(p_k, radius)``: the chords' buffer with radius
    ``radius (1 - ROUNDING) - c_max / 2`` (empty when that is not positive)."""
    pts = np.asarray(xy, dtype=float)
    if pts.shape[0] == 1:
        return shapely.Point(pts[0]).buffer(radius * (1.0 - ROUNDING), quad_segs=quad_segs)
    c = float(np.max(np.hypot(*np.diff(pts, axis=0).T)))
    r = radius * (1.0 - ROUNDING) - 0.5 * c
    if r <= 0.0:
        return shapely.Polygon()
    return shapely.LineString(pts).buffer(r, quad_segs=quad_segs)


def _pieces(
    pts: FloatArray, radius: float, chunk: int, quad_segs: int
) -> tuple[list[Any], list[tuple[int, int]]]:
    """Buffers of consecutive runs of samples and their sample ranges ``(first, last)`` (each
    run shares its first sample with the previous one). A run holds at most ``chunk`` chords;
    a chord longer than twice the median chord is a run by itself, so that one long jump
    (a stop and restart elsewhere, a sparse stretch) does not shrink the buffer of its
    neighbours."""
    n = pts.shape[0]
    if n == 1:
        return [sample_buffer(pts, radius, quad_segs)], [(0, 0)]
    c = np.hypot(*np.diff(pts, axis=0).T)
    long = c > 2.0 * float(np.median(c))
    cuts = sorted({0, n - 1, *np.flatnonzero(long).tolist(), *(np.flatnonzero(long) + 1).tolist()})
    pieces: list[Any] = []
    ranges: list[tuple[int, int]] = []
    for a, b in zip(cuts[:-1], cuts[1:], strict=True):
        if b == a + 1 and long[a]:  # a long chord: its ends' disks (and its own thin buffer)
            ends = [sample_buffer(pts[k : k + 1], radius, quad_segs) for k in (a, b)]
            pieces.append(shapely.union_all([sample_buffer(pts[a : b + 1], radius, quad_segs),
                                             *ends]))
            ranges.append((a, b))
            continue
        for s in range(a, b, chunk):
            e = min(s + chunk, b)
            pieces.append(sample_buffer(pts[s : e + 1], radius, quad_segs))
            ranges.append((s, e))
    return pieces, ranges


def proved_region(xy: ArrayLike, radius: float, *, quad_segs: int = QUAD_SEGS) -> Any:
    """A polygon inside the union of the samples' ``radius``-disks (the union of the pieces'
    buffers, long chords split off): what the samples prove covered."""
    rc = positive(radius, "radius", unit="m")
    pts, _ = path_samples(xy)
    return shapely.union_all(_pieces(pts, rc, CHUNK, quad_segs)[0])


def path_covers(region: Any, xy: ArrayLike, radius: float, *, quad_segs: int = QUAD_SEGS) -> bool:
    """True if the samples prove that every point of ``region`` is within ``radius`` of the
    path through them (module notes: sound, conservative by at most half the largest sample
    spacing plus the polygon error).

    Examples
    --------
    A strip 2 m wide, the path along its middle, samples 0.05 m apart: ``R_c = 1.05`` m is
    enough, ``R_c = 1.0`` m (exact, no slack) is not proved.

    >>> import numpy as np, shapely
    >>> x = np.linspace(-1.1, 11.1, 245)
    >>> xy = np.column_stack([x, np.zeros_like(x)])
    >>> strip = shapely.box(0, -1, 10, 1)
    >>> path_covers(strip, xy, 1.05), path_covers(strip, xy, 1.0)
    (True, False)
    """
    geom = _geometry(region)
    rc = positive(radius, "radius", unit="m")
    pts, _ = path_samples(xy)
    cover = shapely.union_all(_pieces(pts, rc, CHUNK, quad_segs)[0])
    return bool(cover.covers(geom))


def first_covered(
    region: Any,
    t: ArrayLike,
    xy: ArrayLike,
    radius: float,
    *,
    chunk: int = CHUNK,
    quad_segs: int = QUAD_SEGS,
) -> float | None:
    """First sample time at which the samples so far prove the region covered
    (:func:`path_covers` of the prefix), ``None`` if the whole run does not.

    Bisection over the number of chunks (coverage only grows), then over the samples of the
    chunk that completes it; each test is one ``union_all`` and one ``covers``.

    Parameters
    ----------
    region : Region or shapely (Multi)Polygon
    t : array_like, shape (K,)
        Sample times [s], non-decreasing.
    xy : array_like, shape (K, 2)
        Guide-point samples [m].
    radius : float
        ``R_c`` [m].
    """
    geom = _geometry(region)
    rc = positive(radius, "radius", unit="m")
    tt = np.asarray(t, dtype=float).reshape(-1)
    pts, idx = path_samples(xy)
    n_xy = np.asarray(xy).shape[0]
    if tt.size != n_xy:
        raise InvalidParameterError(f"need one time per sample, got {tt.size} and {n_xy}")
    tk = tt[idx]
    chunk = max(int(chunk), 1)
    pieces, ranges = _pieces(pts, rc, chunk, quad_segs)
    shapely.prepare(geom)

    def covered(m: int) -> bool:  # the first m pieces
        return bool(shapely.union_all(pieces[:m]).covers(geom))

    n = len(pieces)
    if not covered(n):
        return None
    lo, hi = 1, n  # pieces[:hi] cover
    while lo < hi:
        mid = (lo + hi) // 2
        if covered(mid):
            hi = mid
        else:
            lo = mid + 1
    base = shapely.union_all(pieces[: hi - 1]) if hi > 1 else shapely.Polygon()
    s0, b = ranges[hi - 1]  # samples [0, b] cover
    a = s0

    def covered_to(k: int) -> bool:
        part = sample_buffer(pts[s0 : k + 1], rc, quad_segs)
        return bool(shapely.union(base, part).covers(geom))

    while a < b:
        mid = (a + b) // 2
        if covered_to(mid):
            b = mid
        else:
            a = mid + 1
    # every b kept was proved (a partial run's buffer uses its own longest chord, so the search
    # is not strictly monotone; the time returned is always a proved one)
    return float(tk[b])
