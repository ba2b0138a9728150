"""Figures of the a6 solvers and of the comparison experiment (issue 6; used by the report).

* :func:`draw_alpha_line` - the ``alpha`` axis of one problem: each obstacle's forbidden
  interval, the merged forbidden set, ``alpha_star`` and the solvers' answers;
* :func:`draw_solver_paths` - the rear-axle paths of the solvers' answers in the leg frame with
  the obstacles' predicted positions at the closest approach;
* :func:`draw_solve_times` - solve time per planning call per solver (box plot, log scale);
* :func:`draw_cost_ratio` - first-plan index relative to the best solver, per scenario;
* :func:`draw_min_clearance` - minimum clearance of the executed runs per solver.

Each takes an Axes, returns the artists and never shows or saves. The record-based ones read
comparison records only (:mod:`coverage_opt.experiments.comparison`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from coverage_opt.trajectory.problem import TrajectoryProblem
from coverage_opt.trajectory.result import SolverResult

__all__ = [
    "SOLVER_COLORS",
    "draw_alpha_line",
    "draw_solver_paths",
    "draw_solve_times",
    "draw_cost_ratio",
    "draw_min_clearance",
]

SOLVER_COLORS = {"interval": "tab:blue", "ipopt": "tab:orange", "socp": "tab:green"}
"""Colour of each solver in every figure."""


def _color(name: str) -> str:
    return SOLVER_COLORS.get(name, "tab:gray")


def draw_alpha_line(
    ax: Any,
    problem: TrajectoryProblem,
    results: Mapping[str, SolverResult] | None = None,
    *,
    span: float | None = None,
) -> list[Any]:
    """Draw the forbidden ``alpha`` intervals of ``problem`` and the solvers' answers.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    problem : TrajectoryProblem
    results : mapping of solver name to SolverResult, optional
    span : float, optional
        Half-width of the shown ``alpha`` range around ``alpha_star`` [m]; default: enough to
        show every finite obstacle interval end.
    """
    from coverage_opt.trajectory.solvers.interval import IntervalSolver, obstacle_intervals

    lo, hi = obstacle_intervals(problem)
    merged = IntervalSolver().solve(problem).details["forbidden"]
    ends = [abs(v - problem.alpha_star) for v in np.concatenate([lo, hi]) if np.isfinite(v)]
    if span is None:
        span = 1.2 * max(ends) if ends else 100.0
    a0, a1 = problem.alpha_star - span, problem.alpha_star + span
    artists: list[Any] = []
    for i, (a, b) in enumerate(zip(lo, hi, strict=True)):
        if a < b:
            artists.append(
                ax.plot([max(a, a0), min(b, a1)], [i + 1, i + 1], lw=6, color="tab:red", alpha=0.6)[
                    0
                ]
            )
    for a, b in merged:
        if a < b and b > a0 and a < a1:
            artists.append(ax.axvspan(max(a, a0), min(b, a1), color="0.85", zorder=0))
    artists.append(ax.axvline(problem.alpha_star, color="k", ls="--", lw=1, label="alpha*"))
    for name, res in (results or {}).items():
        if res.alpha is not None:
            artists.append(
                ax.axvline(
                    res.alpha, color=_color(name), lw=2, label=f"{name} ({res.status.value})"
                )
            )
    ax.set_xlim(a0, a1)
    ax.set_ylim(0, problem.n_obstacles + 1)
    ax.set_xlabel("alpha = a6 D^6 [m]")
    ax.set_ylabel("obstacle")
    ax.legend(loc="upper right", fontsize="small")
    return artists


def draw_solver_paths(
    ax: Any,
    problem: TrajectoryProblem,
    results: Mapping[str, SolverResult],
    *,
    samples: int = 300,
) -> list[Any]:
    """Rear-axle paths ``z4 = F(z1)`` of the answers (leg frame) and the predicted obstacles.

    Obstacles are drawn as their inflated discs (margin ``rho_i``) at the time of the x-wise
    closest approach (middle of their window), with their predicted track.
    """
    from matplotlib.patches import Circle

    fam = problem.family
    z1 = np.linspace(fam.x0, fam.xf, samples)
    artists: list[Any] = []
    for name, res in results.items():
        if res.alpha is None:
            continue
        artists += ax.plot(z1, fam.evaluate(z1, res.alpha), color=_color(name), label=name)
    tau = np.linspace(0.0, problem.horizon, 50)
    for i, ob in enumerate(problem.obstacles):
        track = ob.predict(tau)
        artists += ax.plot(track[:, 0], track[:, 1], color="tab:red", lw=0.8, alpha=0.5)
        if problem.window_active[i]:
            t_mid = float(np.mean(problem.window[i]))
            c = ob.predict(t_mid)
            circ = Circle(tuple(c), problem.margin[i], fill=False, color="tab:red", ls="--")
            ax.add_patch(circ)
            artists.append(circ)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("z1 (leg frame) [m]")
    ax.set_ylabel("z4 [m]")
    ax.legend(loc="best", fontsize="small")
    return artists


def _by_solver(records: Sequence[Mapping[str, Any]]) -> dict[str, list[Mapping[str, Any]]]:
    out: dict[str, list[Mapping[str, Any]]] = {}
    for r in records:
        out.setdefault(r["solver"], []).append(r)
    return out


def draw_solve_times(ax: Any, records: Sequence[Mapping[str, Any]]) -> list[Any]:
    """Box plot of the solve time of every planning call, per solver (log scale) [ms]."""
    groups = _by_solver(records)
    names = list(groups)
    data = [[c["solve_time_s"] * 1e3 for r in groups[n] for c in r["calls"]] for n in names]
    box = ax.boxplot(data, showfliers=True)
    ax.set_xticks(range(1, len(names) + 1), names)
    ax.set_yscale("log")
    ax.set_ylabel("solve time per call [ms]")
    return [box]


def draw_cost_ratio(ax: Any, records: Sequence[Mapping[str, Any]]) -> list[Any]:
    """First-plan index divided by the best solver's, per scenario (verified answers only)."""
    best: dict[str, float] = {}
    for r in records:
        if r["first_verified"] and r["first_objective"] is not None:
            best[r["scenario"]] = min(best.get(r["scenario"], np.inf), r["first_objective"])
    scen = sorted(best)
    pos = {s: k for k, s in enumerate(scen)}
    artists: list[Any] = []
    for name, recs in _by_solver(records).items():
        xs, ys = [], []
        for r in recs:
            if r["first_verified"] and r["scenario"] in best and best[r["scenario"]] > 0:
                xs.append(pos[r["scenario"]])
                ys.append(r["first_objective"] / best[r["scenario"]])
        artists.append(ax.scatter(xs, ys, s=12, color=_color(name), label=name))
    ax.axhline(1.0, color="k", lw=0.8)
    ax.set_xlabel("scenario")
    ax.set_ylabel("index / best")
    ax.legend(fontsize="small")
    return artists


def draw_min_clearance(ax: Any, records: Sequence[Mapping[str, Any]]) -> list[Any]:
    """Minimum clearance of every executed run (finite ones), per solver [m]."""
    groups = _by_solver(records)
    artists: list[Any] = []
    for k, (name, recs) in enumerate(groups.items()):
        vals = [r["min_clearance"] for r in recs if r["min_clearance"] is not None]
        vals = [v for v in vals if np.isfinite(v)]
        x: Any = np.full(len(vals), k + 1.0) + np.linspace(-0.2, 0.2, len(vals)) if vals else []
        artists.append(ax.scatter(x, vals, s=10, color=_color(name)))
    ax.axhline(0.0, color="tab:red", lw=1)
    ax.set_xticks(range(1, len(groups) + 1), list(groups))
    ax.set_ylabel("min clearance |O - O_i| - (r0 + r_i) [m]")
    return artists
