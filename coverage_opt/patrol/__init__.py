"""Stage 2, the patrol: disk centres -> an ordered route of waypoint poses.

In: a :class:`~coverage_opt.cover.DiskCover`. Out: a :class:`PatrolPath` (route through every
centre, poses ``(x, y, theta)``, gear and kind per leg), checked by :func:`check_patrol`.

Modules, from the bottom up (each imports only those above it in this list):

* :mod:`~coverage_opt.patrol.common`: leg kinds, the turn limit, the mode, angle wrapping.
* :mod:`~coverage_opt.patrol.graph`: the neighbour graph (Def. 1 corrected), edges outside a
  non-convex region dropped, bridges between its components, the array view the walk reads.
* :mod:`~coverage_opt.patrol.jumps`: the jump and return paths out of a dead end.
* :mod:`~coverage_opt.patrol.walk`: the start centre and the greedy spiral (:class:`Walk`).
* :mod:`~coverage_opt.patrol.headings`: bisector headings, leg margins, rear-axle refinement.
* :mod:`~coverage_opt.patrol.path`: :class:`PatrolPath` and :func:`plan_patrol`, the entry
  point chaining graph, walk and headings.
* :mod:`~coverage_opt.patrol.check`: :func:`check_patrol`, independent of the planner (it
  imports only :mod:`~coverage_opt.patrol.common`).
"""

from coverage_opt.patrol.check import check_patrol
from coverage_opt.patrol.common import LEG_JUMP, LEG_RETURN, LEG_STEP, MAX_TURN, PatrolMode
from coverage_opt.patrol.graph import (
    NEIGHBOUR_EPS,
    bridge_edges,
    drop_edges_outside,
    lattice_neighbours,
)
from coverage_opt.patrol.headings import leg_margins, refine_headings, waypoint_headings
from coverage_opt.patrol.path import MAX_PATROL_CENTERS, PatrolPath, plan_patrol
from coverage_opt.patrol.walk import Walk, spiral_walk, start_centre

__all__ = [
    "NEIGHBOUR_EPS",
    "MAX_PATROL_CENTERS",
    "MAX_TURN",
    "PatrolMode",
    "Walk",
    "PatrolPath",
    "lattice_neighbours",
    "drop_edges_outside",
    "bridge_edges",
    "start_centre",
    "spiral_walk",
    "waypoint_headings",
    "leg_margins",
    "refine_headings",
    "plan_patrol",
    "check_patrol",
    "LEG_STEP",
    "LEG_JUMP",
    "LEG_RETURN",
]
