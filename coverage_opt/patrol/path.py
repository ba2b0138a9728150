"""Stage 2: the patrol path through the disk centres (seed Sec. III-B, made complete).

The cover stage gives the centres ``A`` of the coverage disks; this stage orders them into a
path ``P`` (eq. (11)) and gives every waypoint a heading for the trajectory stage.

This module holds the result, :class:`PatrolPath`, and the stage's entry point
:func:`plan_patrol`, which chains the steps: the neighbour graph
(:mod:`~coverage_opt.patrol.graph`), the walk (:mod:`~coverage_opt.patrol.walk`, with the jump
searches of :mod:`~coverage_opt.patrol.jumps`) and the headings
(:mod:`~coverage_opt.patrol.headings`). :func:`~coverage_opt.patrol.check.check_patrol` checks
a result independently of all of them.

Everything in this stage is deterministic: the same cover and start give the same path.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from coverage_opt.errors import InvalidParameterError
from coverage_opt.patrol.common import LEG_JUMP, PatrolMode, check_centres, frozen, wrap_arr
from coverage_opt.patrol.graph import (
    NEIGHBOUR_EPS,
    bridge_edges,
    drop_edges_outside,
    lattice_neighbours,
)
from coverage_opt.patrol.headings import leg_margins, refine_headings, waypoint_headings
from coverage_opt.patrol.walk import spiral_walk, start_centre
from coverage_opt.types import FloatArray, IntArray, Pose
from coverage_opt.validate import nonnegative

if TYPE_CHECKING:  # pragma: no cover
    from coverage_opt.cover.disk_cover import DiskCover

__all__ = ["MAX_PATROL_CENTERS", "PatrolPath", "plan_patrol"]

MAX_PATROL_CENTERS = 4_000_000
"""Default largest number of disk centres :func:`plan_patrol` accepts (``max_centers``).

Checked before any graph is built: a larger cover raises
:class:`~coverage_opt.errors.InvalidParameterError` naming both numbers (CLI: exit 2) instead of
running out of memory or for minutes. The patrol is linear in time and memory; measured for
the scaling benchmark (docs/benchmarks.md) at 10^6 centres: about 5-7 s and 0.5 GiB of Python
heap (1 GiB of resident memory with the neighbour graph and the cover), so the default means
about half a minute and 4 GiB. Pass a larger ``max_centers`` if the machine has the memory.
"""


@dataclass(frozen=True, slots=True, eq=False)  # arrays: compared by identity
class PatrolPath:
    """A patrol through the centres of a disk cover.

    Attributes
    ----------
    cover : DiskCover
        The cover whose centres are patrolled.
    mode : {"paper", "complete"}
        How the path was built.
    route : numpy.ndarray of int, shape (M,)
        The **full driven sequence**: the centre index of every waypoint, re-visits along jump
        paths and the closing return included. ``poses[i]`` sits at ``cover.centers[route[i]]``.
    order : numpy.ndarray of int, shape (K,)
        The **first visits**: each visited centre once, in the order it is first reached
        (a subsequence of ``route``). ``K == N`` when every centre is visited.
    poses : numpy.ndarray, shape (M, 3)
        Waypoints ``x, y, theta`` [m, m, rad], one per entry of ``route``; ``theta`` is the
        bisector heading of :func:`waypoint_headings`.
    gears : numpy.ndarray of int8, shape (M - 1,)
        ``+1`` for a leg driven forward, ``-1`` for one driven in reverse (only out of a leaf).
    kinds : numpy.ndarray of int8, shape (M - 1,)
        Leg kinds: :data:`LEG_STEP` (greedy step), :data:`LEG_JUMP`, :data:`LEG_RETURN`.
    closed : bool
        Whether the path ends where it starts (``route[0] == route[-1]``).
    jumps : int
        Number of jump paths.
    jump_length : float
        Total length of the jump legs [m] (each jump path in full, including its last leg into
        the new centre).
    visited_fraction : float
        ``K / N``.
    length : float
        Total length of all legs [m].
    wheelbase : float
        The wheelbase [m] the headings were refined for (0: plain bisectors).
    """

    cover: DiskCover
    mode: str
    route: IntArray
    order: IntArray
    poses: FloatArray
    gears: np.ndarray
    kinds: np.ndarray
    closed: bool
    jumps: int
    jump_length: float
    visited_fraction: float
    length: float
    wheelbase: float = 0.0

    @property
    def waypoints(self) -> tuple[Pose, ...]:
        """The poses as :class:`~coverage_opt.types.Pose` objects."""
        return tuple(Pose(float(x), float(y), float(t)) for x, y, t in self.poses)

    @property
    def leg_lengths(self) -> FloatArray:
        """Length of every leg [m], shape (M - 1,)."""
        return np.hypot(*np.diff(self.poses[:, :2], axis=0).T)

    def metrics(self) -> dict[str, Any]:
        """Summary numbers of the path.

        Returns
        -------
        dict
            ``centers`` N, ``waypoints`` M, ``visited`` K, ``visited_fraction``, ``length`` [m],
            ``lower_bound`` = (N - 1) sqrt(3) R_c [m], ``length_ratio`` = length / lower bound
            (``nan`` for N = 1), ``jumps``, ``jump_length`` [m], ``revisit_length`` [m] (legs
            of jumps and return that end at an already visited centre), ``reverse_legs``,
            ``max_heading_offset`` [rad] (largest ``|theta - leg heading direction|`` over both
            ends of every leg; below pi/2 means every leg is joinable), ``min_rear_margin``
            [rad] (smallest :func:`leg_margins` in the rear-axle frames, only when built with a
            wheelbase, else ``None``), ``closed``, ``mode``.
        """
        n = int(self.cover.centers.shape[0])
        lower = (n - 1) * math.sqrt(3.0) * float(self.cover.radius)
        lengths = self.leg_lengths
        seen = np.zeros(n, dtype=bool)
        seen[self.route[0]] = True
        revisit = 0.0
        for i, c in enumerate(self.route[1:].tolist()):
            if seen[c]:
                revisit += float(lengths[i])
            seen[c] = True
        return {
            "mode": self.mode,
            "closed": self.closed,
            "centers": n,
            "waypoints": int(self.route.size),
            "visited": int(self.order.size),
            "visited_fraction": self.visited_fraction,
            "length": self.length,
            "lower_bound": lower,
            "length_ratio": self.length / lower if lower > 0 else math.nan,
            "jumps": self.jumps,
            "jump_length": self.jump_length,
            "revisit_length": revisit,
            "reverse_legs": int(np.count_nonzero(self.gears < 0)),
            "max_heading_offset": _max_heading_offset(self.poses, self.gears),
            "min_rear_margin": _min_rear_margin_of(self),
        }


def _min_rear_margin_of(path: PatrolPath) -> float | None:
    if path.wheelbase <= 0 or path.route.size < 2:
        return None
    p = path.poses
    return float(leg_margins(p[:, :2], p[:, 2], path.gears, path.wheelbase).min())


def _max_heading_offset(poses: FloatArray, gears: np.ndarray) -> float:
    if poses.shape[0] < 2:
        return 0.0
    d = np.diff(poses[:, :2], axis=0)
    phi = np.arctan2(d[:, 1], d[:, 0]) + np.where(np.asarray(gears) < 0, np.pi, 0.0)
    a = np.abs(wrap_arr(poses[:-1, 2] - phi))
    b = np.abs(wrap_arr(poses[1:, 2] - phi))
    return float(max(a.max(), b.max()))


def plan_patrol(
    cover: DiskCover,
    start: Pose | None = None,
    mode: PatrolMode = "complete",
    closed: bool = False,
    *,
    eps: float = NEIGHBOUR_EPS,
    wheelbase: float = 0.0,
    max_centers: int = MAX_PATROL_CENTERS,
) -> PatrolPath:
    """Plan the patrol through the centres of a cover (Sec. III-B).

    Parameters
    ----------
    cover : DiskCover
        The disk cover (centres in the region's coordinates, lattice indices per eq. (3)).
    start : Pose, optional
        The robot's start pose: the walk starts at the nearest centre and its heading breaks ties
        of the first step. Default: a corner of the pattern (least degree, nearest the boundary),
        heading along the boundary with the boundary on the right.
    mode : {"complete", "paper"}, optional
        ``"paper"``: the paper's greedy spiral, stopping at the first dead end. ``"complete"``:
        jumps on from dead ends until every reachable centre is visited.
    closed : bool, optional
        Return to the start at the end (for repeated patrols).
    eps : float, optional
        Slack of the distance rule for off-lattice centres (see :func:`lattice_neighbours`).
    wheelbase : float, optional
        The robot's ``l`` [m]. When positive, the bisector headings are adjusted with
        :func:`refine_headings` so that every leg is also joinable in the frame of its
        rear-axle points (the frame the trajectory stage plans in). 0 (default): bisectors.
    max_centers : int, optional
        Largest number of centres accepted (:data:`MAX_PATROL_CENTERS`), checked first.

    Returns
    -------
    PatrolPath

    Raises
    ------
    InvalidParameterError
        On an unknown mode, a start pose that is not a :class:`Pose`, an empty cover, a
        ``max_centers`` that is not an integer >= 1, or a cover with more than ``max_centers``
        centres.
    """
    if isinstance(max_centers, bool) or not isinstance(max_centers, int | np.integer):
        raise InvalidParameterError(f"max_centers must be an integer >= 1, got {max_centers!r}")
    if max_centers < 1:
        raise InvalidParameterError(f"max_centers must be an integer >= 1, got {max_centers!r}")
    count = int(np.shape(cover.centers)[0]) if np.ndim(cover.centers) >= 1 else 0
    if count > max_centers:
        raise InvalidParameterError(
            f"the cover has {count} disk centres: expected at most max_centers = {max_centers} "
            "for a patrol (about 7 s and 1 GiB per 10^6 centres; use a larger R_c, a smaller "
            "region or a larger max_centers)"
        )
    if mode not in ("paper", "complete"):
        raise InvalidParameterError(f"patrol mode must be 'paper' or 'complete', got {mode!r}")
    if start is not None and not isinstance(start, Pose):
        raise InvalidParameterError(f"start must be a Pose or None, got {type(start).__name__}")
    if np.asarray(cover.centers).size == 0:
        raise InvalidParameterError(
            f"the cover has no disk centres (cover mode {getattr(cover, 'mode', '?')!r}, "
            f"R_c = {float(cover.radius):g} m): nothing to patrol; the paper mode's Step 4 drops "
            "every centre outside the region, so try a smaller radius or another cover mode"
        )
    centers = check_centres(cover.centers)
    region = cover.region
    polygon = region.polygon
    bd = np.asarray(region.distance_to_boundary(centers), dtype=float)
    graph = lattice_neighbours(cover.lattice, centers, cover.radius, eps)
    if not region.is_convex:
        graph = drop_edges_outside(graph, centers, polygon, bd)
    bridges = None
    if mode == "complete":
        bridges = bridge_edges(graph, centers, polygon, bool(region.is_convex))
    i0, heading, sense = start_centre(centers, bd, polygon, start, np.diff(graph.indptr))
    walk = spiral_walk(
        graph,
        centers,
        bd,
        i0,
        heading,
        sense=sense,
        mode=mode,
        closed=closed,
        bridges=bridges,
        polygon=polygon,
    )
    pts = centers[walk.route]
    wb = nonnegative(wheelbase, "wheelbase", unit="m")
    is_closed = bool(closed and walk.route.size > 1)
    theta = waypoint_headings(pts, walk.gears, is_closed, heading)
    if wb > 0.0:
        theta = refine_headings(pts, walk.gears, theta, is_closed, wb)
    poses = frozen(np.column_stack([pts, theta]))
    lengths = np.hypot(*np.diff(pts, axis=0).T)
    return PatrolPath(
        cover=cover,
        mode=mode,
        route=walk.route,
        order=walk.order,
        poses=poses,
        gears=walk.gears,
        kinds=walk.kinds,
        closed=is_closed,
        jumps=walk.jumps,
        jump_length=float(lengths[walk.kinds == LEG_JUMP].sum()),
        visited_fraction=walk.order.size / centers.shape[0],
        length=float(lengths.sum()),
        wheelbase=wb,
    )
