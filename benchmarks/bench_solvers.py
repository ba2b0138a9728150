"""Benchmark: problem build + solve time per re-plan for the three a6 solvers (issue 6).

Not a test. In one run, on the same problems, it times every solver on sequences of re-plans
of legs with 5 moving obstacles and 200 clearance samples per obstacle window (plus 200
steering samples):

* the re-plan problems are those of a real re-planning run (the robot follows the interval
  solver's plans, obstacles move at constant velocity and are re-measured every Ts = 0.5 s);
* ``build`` = :func:`build_problem` (shared by all solvers), ``solve`` = ``solver.solve``;
* **warm** = the steady state of a re-planning loop: compiled backend reused (CasADi ``nlpsol``
  built once per shape, cvxpy problems canonicalised once, DPP re-solves), IPOPT warm-started
  from its own previous ``a6``; the first call of each solver (compile) is timed separately as
  **cold**;
* every timing is the median of ``--repeat`` runs of the same call; the table reports medians
  and 95th percentiles over all re-plans, and the speed-up ratios
  ``(build + solve)[ipopt or socp] / (build + solve)[interval]`` (and the same for solve only).

Run: ``python benchmarks/bench_solvers.py [--legs 4] [--repeat 5] [--json FILE]``.
Targets (issue 6): interval >= 100x faster than warm ipopt and >= 30x faster than warm socp.
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from coverage_opt.leg import plan_leg  # noqa: E402
from coverage_opt.obstacles import Obstacle  # noqa: E402
from coverage_opt.trajectory.problem import build_problem  # noqa: E402
from coverage_opt.trajectory.replan import measure_obstacles  # noqa: E402
from coverage_opt.trajectory.solvers import REGISTRY  # noqa: E402
from coverage_opt.types import Pose  # noqa: E402
from coverage_opt.vehicle import Vehicle  # noqa: E402

N_OBSTACLES = 5
N_SAMPLES = 200


def replan_inputs(seed: int, vehicle: Vehicle, ts: float = 0.5):
    """Inputs of the re-plans of one leg: list of (z_now, z_goal, t, T, measured).

    Obstacles are redrawn (same generator) until every re-plan of the leg is feasible for the
    interval solver: the benchmark times the regular re-planning regime, not failures.
    """
    rng = np.random.default_rng(seed)
    for _ in range(200):
        seq = _draw(rng, vehicle, ts)
        if seq is not None:
            return seq
    raise RuntimeError(f"no feasible leg found for seed {seed}")


def _draw(rng: np.random.Generator, vehicle: Vehicle, ts: float):
    length = float(rng.uniform(9.0, 13.0))
    goal = Pose(length, float(rng.uniform(-1.0, 1.0)), float(rng.uniform(-0.2, 0.2)))
    start = Pose(0.0, 0.0, float(rng.uniform(-0.2, 0.2)))
    duration = length * 1.15
    obstacles = []
    for _ in range(N_OBSTACLES):
        frac = float(rng.uniform(0.25, 0.8))
        meet = np.array([frac * goal.x, frac * goal.y + rng.uniform(-0.8, 0.8)])
        v = rng.normal(0.0, 0.5, size=2)
        obstacles.append(
            Obstacle(tuple(meet - v * frac * duration), float(rng.uniform(0.2, 0.5)), tuple(v))
        )
    plan = plan_leg(start, goal, vehicle, t_arrival=duration)
    out = []
    solver = REGISTRY["interval"]
    q = plan.start_state
    t = 0.0
    while duration - t > 1e-9 and len(out) < 20:
        p = plan_leg(q, goal, vehicle, t_start=t, t_arrival=duration, frame=plan.frame)
        meas = measure_obstacles(obstacles, t, plan.frame)
        prob = build_problem(p.z_start, p.z_goal, t, duration, vehicle, meas, n_samples=N_SAMPLES)
        res = solver.solve(prob)
        if not res.ok:
            return None
        out.append((p.z_start, p.z_goal, t, duration, meas))
        q = p.states(min(t + ts, duration), res.alpha)
        t = min(t + ts, duration)
    return out


def _median_time(fn, repeat: int) -> tuple[float, object]:
    times = []
    value = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        value = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), value


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--legs", type=int, default=4, help="legs (re-plan sequences) [4]")
    ap.add_argument("--repeat", type=int, default=5, help="repeats per timed call [5]")
    ap.add_argument("--json", default=None, help="write the results to this JSON file")
    args = ap.parse_args(argv)
    vehicle = Vehicle(max_steer=0.7)
    seqs = [replan_inputs(seed, vehicle) for seed in range(args.legs)]
    names = list(REGISTRY)
    # fresh instances: nothing compiled yet -> the first call is cold
    solvers = {n: type(REGISTRY[n])() for n in names}
    cold = {}
    rows = {n: {"build": [], "solve": [], "status": []} for n in names}
    for seq in seqs:
        prev = {n: None for n in names}
        for z_now, z_goal, t, T, meas in seq:

            def build(z_now=z_now, z_goal=z_goal, t=t, T=T, meas=meas):
                return build_problem(z_now, z_goal, t, T, vehicle, meas, n_samples=N_SAMPLES)

            t_build, prob = _median_time(build, args.repeat)
            assert prob.shape == (N_OBSTACLES, N_SAMPLES, N_SAMPLES)
            for n in names:
                opts = {"warm_a6": prev[n]}
                if n not in cold:
                    t0 = time.perf_counter()
                    solvers[n].solve(prob, options=opts)
                    cold[n] = time.perf_counter() - t0
                t_solve, res = _median_time(
                    lambda n=n, prob=prob, opts=opts: solvers[n].solve(prob, options=opts),
                    args.repeat,
                )
                rows[n]["build"].append(t_build)
                rows[n]["solve"].append(t_solve)
                rows[n]["status"].append(res.status.value)
                prev[n] = res.a6 if res.ok else prev[n]
    summary = {}
    for n in names:
        b = np.array(rows[n]["build"])
        s = np.array(rows[n]["solve"])
        tot = b + s
        summary[n] = {
            "replans": int(s.size),
            "build_ms_median": 1e3 * float(np.median(b)),
            "solve_ms_median": 1e3 * float(np.median(s)),
            "solve_ms_p95": 1e3 * float(np.quantile(s, 0.95)),
            "total_ms_median": 1e3 * float(np.median(tot)),
            "total_ms_p95": 1e3 * float(np.quantile(tot, 0.95)),
            "cold_first_call_ms": 1e3 * cold[n],
            "ok": sum(st in ("optimal", "feasible") for st in rows[n]["status"]),
        }
    ref_tot = np.array(rows["interval"]["build"]) + np.array(rows["interval"]["solve"])
    ref_sol = np.array(rows["interval"]["solve"])
    ratios = {}
    for n in names[1:]:
        tot = np.array(rows[n]["build"]) + np.array(rows[n]["solve"])
        sol = np.array(rows[n]["solve"])
        ratios[n] = {
            "total_median_ratio": float(np.median(tot) / np.median(ref_tot)),
            "solve_median_ratio": float(np.median(sol) / np.median(ref_sol)),
            "total_per_replan_ratio_median": float(np.median(tot / ref_tot)),
        }
    print(
        f"re-plans: {summary['interval']['replans']} ({args.legs} legs), "
        f"{N_OBSTACLES} obstacles x {N_SAMPLES} samples, repeat {args.repeat}, "
        f"host {platform.node()}, python {platform.python_version()}"
    )
    print(
        f"{'solver':<9}{'build ms':>10}{'solve ms':>10}{'p95':>9}{'total ms':>10}{'p95':>9}"
        f"{'cold ms':>10}{'ok':>5}"
    )
    for n in names:
        r = summary[n]
        print(
            f"{n:<9}{r['build_ms_median']:>10.3f}{r['solve_ms_median']:>10.3f}"
            f"{r['solve_ms_p95']:>9.3f}{r['total_ms_median']:>10.3f}{r['total_ms_p95']:>9.3f}"
            f"{r['cold_first_call_ms']:>10.1f}{r['ok']:>5}"
        )
    for n, r in ratios.items():
        print(
            f"speed-up of interval over warm {n}: build+solve {r['total_median_ratio']:.1f}x "
            f"(median of per-replan ratios {r['total_per_replan_ratio_median']:.1f}x), "
            f"solve only {r['solve_median_ratio']:.1f}x"
        )
    if args.json:
        Path(args.json).write_text(
            json.dumps({"summary": summary, "ratios": ratios}, indent=2) + "\n"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
