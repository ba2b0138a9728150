"""The car: kinematic model (12), chained form, polynomial legs between poses, Dubins paths.

In: guide-point poses and a :class:`Vehicle`. Out: a :class:`LegPlan` (leg frame, polynomial
family, time law) whose inputs ``(u1, u2)`` drive model (12); :func:`verify_leg` integrates the
model under them as the independent check.

Modules:

* :mod:`.vehicle` -- :class:`Vehicle`, the kinematic model (12) and the chained-form maps;
* :mod:`.chained` -- :class:`PolynomialFamily`, the one-parameter family ``F(z1; alpha)``;
* :mod:`.frame` -- :class:`LegFrame` (origin at the start's rear axle) and the chart checks;
* :mod:`.leg` -- :class:`LegPlan` with its time law, :func:`plan_leg` and :func:`replan`;
* :mod:`.integrate` -- :func:`integrate_inputs` and :func:`verify_leg` (model (12) integrated);
* :mod:`.dubins` -- Dubins paths, joining poses that one chained-form leg cannot;
* :mod:`.route`, :mod:`.route_eval`, :mod:`.timing` -- waypoint states over the whole route,
  the legs between them, the time law with its slow-down for the steering rate;
* :mod:`.dubins_chain` -- the Dubins reference of a route (a yardstick for the executed path).
* :mod:`.cc_turns` -- continuous-curvature (clothoid-arc-clothoid) paths: the route's via states.
"""

from __future__ import annotations

from coverage_opt.motion.chained import INDEX_ORDER, Index, PolynomialFamily
from coverage_opt.motion.dubins import DubinsPath, dubins_end, dubins_path, dubins_waypoints
from coverage_opt.motion.frame import LegFrame, wrap_angle
from coverage_opt.motion.integrate import LegVerification, integrate_inputs, verify_leg
from coverage_opt.motion.leg import LegPlan, plan_leg, replan
from coverage_opt.motion.vehicle import (
    Vehicle,
    chained_to_inputs,
    chained_to_state,
    guide_to_rear,
    inputs_to_chained,
    kinematics,
    rear_to_guide,
    state_to_chained,
)

__all__ = [
    "Vehicle",
    "kinematics",
    "state_to_chained",
    "chained_to_state",
    "inputs_to_chained",
    "chained_to_inputs",
    "guide_to_rear",
    "rear_to_guide",
    "Index",
    "INDEX_ORDER",
    "PolynomialFamily",
    "LegFrame",
    "wrap_angle",
    "LegPlan",
    "plan_leg",
    "replan",
    "LegVerification",
    "integrate_inputs",
    "verify_leg",
    "DubinsPath",
    "dubins_path",
    "dubins_end",
    "dubins_waypoints",
]
