"""Stage 2, the patrol: disk centres -> an ordered route of waypoint poses.

In: a :class:`~coverage_opt.cover.DiskCover`. Out: a :class:`PatrolPath` (route through every
centre, poses ``(x, y, theta)``, gear and kind per leg), checked by :func:`check_patrol`.
"""
