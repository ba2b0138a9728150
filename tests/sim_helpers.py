"""Test helper: a free-space leg executor (a6*, re-planned every Ts, obstacles NOT avoided).

Used only to test the patrol-level loop, metrics, export and animation independently of the
solvers; the real executor is :func:`coverage_opt.sim.legs.replan_executor`.
"""

from __future__ import annotations

import numpy as np

from coverage_opt.motion.integrate import integrate_inputs
from coverage_opt.motion.leg import plan_leg, replan
from coverage_opt.sim.legs import LegRequest, LegRun


def free_space_executor(vehicle, sample_period=0.5, dt=0.05, index="length"):
    def run(req: LegRequest) -> LegRun:
        t_arr = None if req.duration is None else req.t_start + req.duration
        plan = plan_leg(
            req.state, req.goal, vehicle, t_start=req.t_start, t_arrival=t_arr,
            goal_steer=req.goal_steer,
        )
        state = np.asarray(req.state, dtype=float)
        t_now, t_end = req.t_start, plan.t_arrival
        ts, qs, us, steps, replans = [], [], [], [0], []
        n = 0
        while t_now < t_end - 1e-9:
            alpha = plan.optimal_alpha(index)
            sensed = [m.index for m in req.sense(t_now, state)]
            replans.append(
                {
                    "t": t_now,
                    "status": "optimal",
                    "a6": plan.a6_from_alpha(alpha),
                    "objective": plan.objective(alpha, index),
                    "lower_bound": None,
                    "solve_time_s": 0.0,
                    "build_time_s": 0.0,
                    "sensed": sensed,
                }
            )
            t_next = min(t_now + sample_period, t_end)
            k = max(int(np.ceil((t_next - t_now) / dt - 1e-9)), 1)
            grid = np.linspace(t_now, t_next, k + 1)
            q = integrate_inputs(vehicle, state, grid, plan.input_function(alpha))
            u = plan.inputs(grid, alpha)
            ts.append(grid)  # both end instants: step boundaries appear twice
            qs.append(q)
            us.append(u)
            n += grid.size
            steps.append(n)
            state, t_now = q[-1], t_next
            if t_now < t_end - 1e-9:
                plan = replan(plan, t_now, state=state)
        return LegRun(
            t=np.concatenate(ts),
            states=np.concatenate(qs),
            inputs=np.concatenate(us),
            steps=np.array(steps),
            reached=True,
            status="reached",
            replans=replans,
            fallbacks=[],
        )

    return run
