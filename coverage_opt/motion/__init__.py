"""The car: kinematic model (12), chained form, polynomial legs between poses, Dubins paths.

In: guide-point poses and a :class:`Vehicle`. Out: a :class:`LegPlan` (leg frame, polynomial
family, time law) whose inputs ``(u1, u2)`` drive model (12); :func:`verify_leg` integrates the
model under them as the independent check.
"""
