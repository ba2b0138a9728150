"""The solver comparison experiment (issue 6, item 8): suite, runner records, summary.

A **suite** (TOML, e.g. ``experiments/solver_comparison.toml``) lists the solvers, a default
robot and planner, a seeded **generator spec** and named hand-made cases::

    name = "solver_comparison"
    solvers = ["interval", "ipopt", "socp"]
    free_coefficients = [1, 3]  # optional, default [1]: p = 1 with every solver, each p > 1
                                # with the solvers that optimise p coefficients (not interval)
    [robot]                     # default robot of generated cases (scenario [robot] keys)
    [planner]                   # default planner (scenario [planner] keys; solver ignored)
    [generate]
    seed = 6                    # numpy.random.default_rng(seed)
    count = 66                  # generated scenarios, kinds cycled in KINDS order
    kinds = ["free", ...]       # optional subset of KINDS
    [[cases]]                   # a full scenario table (name, robot, segment, planner,
    name = "S1-like"            # obstacles), or {file = "scenarios/x.toml"} relative to
    ...                         # the suite file

Generated kinds (:data:`KINDS`): ``free``; ``static_on`` / ``static_beside`` (static obstacles
on / beside the leg); ``head_on``, ``crossing``, ``overtaking`` (one mover timed to meet the
robot); ``velocity_change`` (movers whose true velocity changes mid-leg, unannounced);
``crowd`` (4-8 mixed obstacles); ``tight_steering`` (small ``max_steer`` with an obstacle on
the leg); ``blocked`` (an obstacle parked on the goal: no feasible ``a6`` until it leaves, or
ever).

:func:`iter_records` runs every case with every solver through the re-planning loop and yields
one plain-data **record** per (case, solver) as it finishes (the command writes JSON lines and
skips records already present: resume). :func:`summarize` turns records into the per-solver
table; the report (issue 7) and :mod:`coverage_opt.plotting.solvers` read records only.

**Free coefficients as a factor** (issue 13). A *solver label* is a registry name (``p = 1``) or
``NAME_pP`` (``"ipopt_p3"``: that solver with ``P`` free coefficients in every plan;
:func:`parse_label`). The suite's ``free_coefficients`` list expands its solvers into labels
(:attr:`ComparisonSuite.solvers`); ``interval`` is one-dimensional and gets ``p = 1`` only. A
record's ``solver`` is its label; records with ``p > 1`` also carry ``free_coefficients``
(``p = 1`` records are unchanged). Summary rows are per label, so ``p = 3`` sits beside
``p = 1``, with ``first_beyond_interval``: cases whose first plan this label solved (verified)
and ``interval`` did not.
"""

from __future__ import annotations

import functools
import math
import platform
import time
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from coverage_opt.errors import ScenarioError
from coverage_opt.experiments.meta import git_commit, package_versions
from coverage_opt.motion.vehicle import Vehicle
from coverage_opt.scenario.schema import Integer, validate_table
from coverage_opt.scenario.spec import (
    PLANNER_SCHEMA,
    ROBOT_SCHEMA,
    PlannerSettings,
    Scenario,
    SegmentSpec,
    load_scenario,
    scenario_from_dict,
)
from coverage_opt.trajectory.obstacles import Obstacle
from coverage_opt.types import Pose

__all__ = [
    "KINDS",
    "parse_label",
    "solver_label",
    "ComparisonCase",
    "ComparisonSuite",
    "load_suite",
    "parse_suite",
    "generate_cases",
    "run_case",
    "iter_records",
    "record_key",
    "summarize",
    "format_summary",
]

KINDS: tuple[str, ...] = (
    "free",
    "static_on",
    "static_beside",
    "head_on",
    "crossing",
    "overtaking",
    "velocity_change",
    "crowd",
    "tight_steering",
    "blocked",
)
"""Generated scenario kinds, in the order they are cycled."""


@dataclass(frozen=True, slots=True)
class ComparisonCase:
    """One scenario of the comparison.

    Attributes
    ----------
    name : str
    kind : str
        Generator kind, or ``"named"`` for hand-made cases.
    seed : int or None
        Generator seed of this case (``None`` for named cases).
    scenario : Scenario
    """

    name: str
    kind: str
    seed: int | None
    scenario: Scenario


def solver_label(solver: str, free_coefficients: int = 1) -> str:
    """The label of ``solver`` with ``free_coefficients`` (``"ipopt_p3"``; the name for 1)."""
    return solver if free_coefficients == 1 else f"{solver}_p{free_coefficients}"


def parse_label(label: str) -> tuple[str, int]:
    """``(solver, p)`` of a solver label (see the module docstring).

    Raises
    ------
    ScenarioError
        An unknown solver, a malformed ``_pP`` suffix, or ``interval`` with ``p > 1``.

    Examples
    --------
    >>> parse_label("socp_p3"), parse_label("interval")
    (('socp', 3), ('interval', 1))
    """
    from coverage_opt.motion.chained import MAX_FREE_COEFFICIENTS
    from coverage_opt.trajectory.solvers import REGISTRY

    name, sep, tail = str(label).partition("_p")
    p = 1
    if sep:
        if not tail.isdigit() or not 1 <= int(tail) <= MAX_FREE_COEFFICIENTS:
            raise ScenarioError(
                f"solver label {label!r}: expected NAME or NAME_pP with P in "
                f"1..{MAX_FREE_COEFFICIENTS}"
            )
        p = int(tail)
    if name not in REGISTRY:
        raise ScenarioError(f"solvers: unknown solver {name!r}; valid: {', '.join(REGISTRY)}")
    if p > 1 and name == "interval":
        raise ScenarioError(
            f"solver label {label!r}: interval is the one-parameter closed form (p = 1 only)"
        )
    return name, p


@dataclass(frozen=True, slots=True)
class ComparisonSuite:
    """A parsed suite: name, solver labels (``p = 1`` names first, then ``NAME_pP``) and
    cases (generated first, then named)."""

    name: str
    solvers: tuple[str, ...]
    cases: tuple[ComparisonCase, ...]
    source: str | None = None


MAX_GENERATED_CASES = 100_000
"""Largest ``generate.count`` of a suite (checked before any case is drawn)."""

_GENERATE_SCHEMA = {
    "seed": Integer(ge=0),
    "count": Integer(ge=0, le=MAX_GENERATED_CASES),
}


def _kinds(value: Any, path: str) -> tuple[str, ...]:
    if not isinstance(value, list) or not value or not all(isinstance(v, str) for v in value):
        raise ScenarioError(f"{path}: expected a non-empty array of kind names, got {value!r}")
    bad = [v for v in value if v not in KINDS]
    if bad:
        raise ScenarioError(f"{path}: unknown kind(s) {bad}; expected some of {list(KINDS)}")
    return tuple(value)


def parse_suite(data: Mapping[str, Any], *, base: Path | None = None, source: str | None = None):
    """Validate a suite document (as from :func:`tomllib.loads`) into a :class:`ComparisonSuite`.

    Raises
    ------
    ScenarioError
        Naming the offending key.
    """
    from coverage_opt.trajectory.solvers import REGISTRY

    allowed = {"name", "solvers", "free_coefficients", "robot", "planner", "generate", "cases"}
    for key in data:
        if key not in allowed:
            raise ScenarioError(
                f"{key}: unknown key (expected one of: {', '.join(sorted(allowed))})"
            )
    name = data.get("name", "solver_comparison")
    if not isinstance(name, str) or not name:
        raise ScenarioError(f"name: expected a non-empty string, got {name!r}")
    solvers = data.get("solvers", list(REGISTRY))
    if not isinstance(solvers, list) or not solvers:
        raise ScenarioError(f"solvers: expected a non-empty array of names, got {solvers!r}")
    for s in solvers:
        if not isinstance(s, str):
            raise ScenarioError(f"solvers: unknown solver {s!r} (expected a solver name)")
        parse_label(s)
    ps = data.get("free_coefficients", [1])
    if (
        not isinstance(ps, list)
        or not ps
        or not all(isinstance(v, int) and not isinstance(v, bool) for v in ps)
    ):
        raise ScenarioError(
            f"free_coefficients: expected a non-empty array of integers, got {ps!r}"
        )
    labels = [s for s in solvers] if 1 in ps else []
    for p_val in ps:
        if p_val != 1:
            labels += [
                solver_label(s, p_val) for s in solvers if "_p" not in s and s != "interval"
            ]
    for lab in labels:
        parse_label(lab)
    solvers = list(dict.fromkeys(labels))
    robot = validate_table(data.get("robot", {}), ROBOT_SCHEMA, "robot")
    planner = validate_table(data.get("planner", {}), PLANNER_SCHEMA, "planner")
    vehicle_keys = set(Vehicle.__dataclass_fields__)  # the schema also has non-vehicle keys
    vehicle = Vehicle(**{k: v for k, v in robot.items() if k in vehicle_keys})
    settings = PlannerSettings(**planner)
    cases: list[ComparisonCase] = []
    gen = data.get("generate")
    if gen is not None:
        if not isinstance(gen, dict):
            raise ScenarioError("generate: expected a table")
        kinds = _kinds(gen["kinds"], "generate.kinds") if "kinds" in gen else KINDS
        spec = validate_table(
            {k: v for k, v in gen.items() if k != "kinds"}, _GENERATE_SCHEMA, "generate"
        )
        cases.extend(generate_cases(spec["seed"], spec["count"], vehicle, settings, kinds))
    raw_cases = data.get("cases", [])
    if not isinstance(raw_cases, list) or not all(isinstance(c, dict) for c in raw_cases):
        raise ScenarioError("cases: expected an array of tables ([[cases]])")
    for i, entry in enumerate(raw_cases):
        if "file" in entry:
            if set(entry) != {"file"}:
                raise ScenarioError(f"cases[{i}]: a file case has only the key 'file'")
            path = Path(entry["file"])
            if base is not None and not path.is_absolute():
                path = base / path
            sc = load_scenario(path)
        else:
            try:
                sc = scenario_from_dict(entry, default_name=f"case-{i}", source=source)
            except ScenarioError as exc:
                raise ScenarioError(f"cases[{i}]: {exc}") from exc
        if sc.segment is None:
            raise ScenarioError(f"cases[{i}] ({sc.name}): needs a [segment] table")
        cases.append(ComparisonCase(sc.name, "named", None, sc))
    names = [c.name for c in cases]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise ScenarioError(f"cases: duplicate scenario names {dup}")
    return ComparisonSuite(name=name, solvers=tuple(solvers), cases=tuple(cases), source=source)


def load_suite(path: str | Path) -> ComparisonSuite:
    """Read a suite file (see :func:`parse_suite`); relative case files resolve beside it."""
    from coverage_opt.fileio import read_toml

    p = Path(path)
    data = read_toml(p, "suite file", error=ScenarioError)
    try:
        return parse_suite(data, base=p.parent, source=str(p))
    except ScenarioError as exc:
        raise ScenarioError(f"{p}: {exc}") from exc


# ====================================================================== generator
def _leg(rng: np.random.Generator, vehicle: Vehicle):
    length = float(rng.uniform(8.0, 14.0))
    yf = float(rng.uniform(-1.5, 1.5))
    th0 = float(rng.uniform(-0.3, 0.3))
    thf = float(rng.uniform(-0.3, 0.3))
    duration = length / vehicle.speed * float(rng.uniform(1.0, 1.3))
    return Pose(0.0, 0.0, th0), Pose(length, yf, thf), duration


def _on_leg(start: Pose, goal: Pose, frac: float, lateral: float = 0.0) -> np.ndarray:
    a = np.array([start.x, start.y])
    b = np.array([goal.x, goal.y])
    d = b - a
    n = np.array([-d[1], d[0]]) / np.hypot(*d)
    return a + frac * d + lateral * n


def _meeting(start, goal, duration, frac, velocity, lateral=0.0):
    """Start position of a mover with ``velocity`` that reaches the leg point at ``frac``
    (plus ``lateral``) when the robot does (at about ``frac * duration``)."""
    p = _on_leg(start, goal, frac, lateral)
    return p - np.asarray(velocity) * frac * duration


def _make(
    kind: str, rng: np.random.Generator, vehicle: Vehicle
) -> tuple[Vehicle, Pose, Pose, float, list[Obstacle]]:
    start, goal, duration = _leg(rng, vehicle)
    speed = np.hypot(goal.x - start.x, goal.y - start.y) / duration
    d = np.array([goal.x - start.x, goal.y - start.y])
    u = d / np.hypot(*d)
    nrm = np.array([-u[1], u[0]])
    obs: list[Obstacle] = []

    def radius() -> float:
        return float(rng.uniform(0.2, 0.7))

    def meeting_mover(v: np.ndarray, frac: float, lateral: float = 0.0) -> None:
        # a mover with velocity v that reaches the leg point at frac (plus lateral) when the
        # robot does; the radius is drawn after the caller's draws, as before
        obs.append(
            Obstacle(tuple(_meeting(start, goal, duration, frac, v, lateral)), radius(), tuple(v))
        )

    if kind == "static_on":
        for frac in rng.uniform(0.3, 0.7, size=int(rng.integers(1, 3))):
            obs.append(Obstacle(tuple(_on_leg(start, goal, frac, rng.normal(0, 0.2))), radius()))
    elif kind == "static_beside":
        for frac in rng.uniform(0.25, 0.75, size=int(rng.integers(1, 4))):
            side = float(rng.choice([-1.0, 1.0]))
            lat = side * float(rng.uniform(1.0, 2.2))
            obs.append(Obstacle(tuple(_on_leg(start, goal, frac, lat)), radius()))
    elif kind == "head_on":
        v = -u * float(rng.uniform(0.3, 1.2)) * speed
        meeting_mover(v, float(rng.uniform(0.35, 0.65)), rng.normal(0, 0.3))
    elif kind == "crossing":
        side = float(rng.choice([-1.0, 1.0]))
        v = side * nrm * float(rng.uniform(0.3, 1.0))
        meeting_mover(v, float(rng.uniform(0.3, 0.7)))
    elif kind == "overtaking":
        v = u * speed * float(rng.uniform(1.4, 2.2))
        meeting_mover(v, float(rng.uniform(0.4, 0.7)), rng.normal(0, 0.3))
    elif kind == "velocity_change":
        for _ in range(int(rng.integers(1, 3))):
            frac = float(rng.uniform(0.35, 0.7))
            v0 = nrm * float(rng.choice([-1.0, 1.0])) * float(rng.uniform(0.2, 0.6))
            t_meet = frac * duration
            t_change = float(rng.uniform(0.3, 0.9)) * t_meet
            v1 = -v0 + u * float(rng.normal(0, 0.3))
            p_meet = _on_leg(start, goal, frac, 0.0)
            # after the (unannounced) change it reaches the leg when the robot does
            p0 = p_meet - v0 * t_change - v1 * (t_meet - t_change)
            obs.append(Obstacle(tuple(p0), radius(), tuple(v0), schedule=((t_change, *v1),)))
    elif kind == "crowd":
        for _ in range(int(rng.integers(4, 9))):
            frac = float(rng.uniform(0.15, 0.85))
            mode = int(rng.integers(0, 3))
            if mode == 0:
                obs.append(
                    Obstacle(tuple(_on_leg(start, goal, frac, rng.uniform(-2.5, 2.5))), radius())
                )
            else:
                meeting_mover(rng.normal(0, 0.5, size=2), frac, rng.uniform(-1.5, 1.5))
    elif kind == "tight_steering":
        vehicle = replace(vehicle, max_steer=float(rng.uniform(0.12, 0.3)))
        frac = float(rng.uniform(0.4, 0.6))
        obs.append(
            Obstacle(
                tuple(_on_leg(start, goal, frac, rng.normal(0, 0.5))), float(rng.uniform(0.2, 0.5))
            )
        )
    elif kind == "blocked":
        p = np.array([goal.x, goal.y])
        if rng.uniform() < 0.5:  # parked on the goal for good
            obs.append(Obstacle(tuple(p), radius()))
        else:  # parked on the goal, leaves later (unannounced)
            leave = float(rng.uniform(0.3, 0.9)) * duration
            obs.append(Obstacle(tuple(p), radius(), (0.0, 0.0), schedule=((leave, *(nrm * 1.5)),)))
    elif kind != "free":  # pragma: no cover - KINDS is closed
        raise ScenarioError(f"unknown kind {kind!r}")
    return vehicle, start, goal, duration, obs


def _ends_clear(vehicle, start, goal, duration, obstacles, *, check_goal: bool) -> bool:
    """No obstacle within ``r0 + r_i + l + 0.3`` of the start at ``t = 0`` (nor of the goal at
    the arrival when ``check_goal``): generated cases do not start in (or end in) a collision."""
    for ob in obstacles:
        need = vehicle.radius + ob.radius + vehicle.wheelbase + 0.3
        if np.hypot(*(ob.position(0.0) - [start.x, start.y])) < need:
            return False
        if check_goal and np.hypot(*(ob.position(duration) - [goal.x, goal.y])) < need:
            return False
    return True


def generate_cases(
    seed: int,
    count: int,
    vehicle: Vehicle,
    planner: PlannerSettings,
    kinds: Sequence[str] = KINDS,
) -> list[ComparisonCase]:
    """``count`` seeded scenarios cycling through ``kinds``.

    Case ``j`` uses ``numpy.random.default_rng([seed, j])``, so a case does not depend on how
    many others are generated; a draw whose obstacles overlap the start at ``t = 0`` (or the
    goal at the arrival, except for ``blocked``) is redrawn from the same generator.

    Examples
    --------
    >>> cases = generate_cases(1, 3, Vehicle(), PlannerSettings())
    >>> [c.kind for c in cases], cases[0].name
    (['free', 'static_on', 'static_beside'], 'gen-000-free')
    """
    out = []
    for j in range(count):
        kind = kinds[j % len(kinds)]
        rng = np.random.default_rng([seed, j])
        for _ in range(100):  # redraw until the ends are clear (except the goal of "blocked")
            veh, start, goal, duration, obs = _make(kind, rng, vehicle)
            if _ends_clear(veh, start, goal, duration, obs, check_goal=kind != "blocked"):
                break
        name = f"gen-{j:03d}-{kind}"
        sc = Scenario(
            name=name,
            vehicle=veh,
            planner=planner,
            segment=SegmentSpec(start=start, goal=goal, duration=duration),
            obstacles=tuple(obs),
        )
        out.append(ComparisonCase(name, kind, seed * 100000 + j, sc))
    return out


# ====================================================================== runner
def record_key(record: Mapping[str, Any]) -> tuple[str, str]:
    """``(scenario, solver label)`` identifying a record (resume skips keys already written)."""
    return str(record["scenario"]), str(record["solver"])


@functools.cache
def _commit() -> str | None:
    """The checkout's commit, asked of git once per process (every record carries it)."""
    return git_commit()


def run_case(case: ComparisonCase, solver: str, *, dt: float = 0.05) -> dict[str, Any]:
    """Run one case with one solver label through the re-planning loop; return its record.

    The record holds per planning call ``t``, ``purpose``, ``status``, ``a6``, ``objective``,
    ``lower_bound``, ``solve_time_s``, ``build_time_s``, ``verified``, ``verifier_disagrees``
    and ``min_margin``; per run ``min_clearance``, ``collision``, ``arrived``, fallbacks and the
    first plan's figures (the same problem for every solver). A label ``NAME_pP`` runs ``NAME``
    with ``P`` free coefficients (the case's ``[planner] free_coefficients`` replaced); such a
    record adds ``free_coefficients`` and the first plan's ``first_coefficients``.
    """
    from coverage_opt.trajectory.segment import replan_segment

    name, p = parse_label(solver)
    sc = case.scenario
    if p != sc.planner.free_coefficients:
        sc = replace(sc, planner=replace(sc.planner, free_coefficients=p))
    started = time.perf_counter()
    run = replan_segment(sc, name, dt=dt)
    first = run.replans[0]
    calls = [
        {
            k: getattr(r, k)
            for k in (
                "t",
                "purpose",
                "status",
                "a6",
                "objective",
                "lower_bound",
                "solve_time_s",
                "build_time_s",
                "problem_time_s",
                "verified",
                "verifier_disagrees",
                "min_margin",
                "driven",
            )
        }
        for r in run.replans
    ]
    extra: dict[str, Any] = {}
    if p > 1:
        extra = {
            "free_coefficients": p,
            "first_coefficients": None if first.coefficients is None else list(first.coefficients),
        }
    return {
        "suite_version": 1,
        "scenario": case.name,
        "kind": case.kind,
        "seed": case.seed,
        "solver": solver,
        "n_obstacles": len(sc.obstacles),
        "max_steer": sc.vehicle.max_steer,
        "first_status": first.status,
        "first_verified": first.verified,
        "first_a6": first.a6,
        "first_objective": first.objective,
        "first_lower_bound": first.lower_bound,
        "calls": calls,
        "n_replans": run.n_replans,
        "n_calls": len(run.replans),
        "fallbacks": [f.to_dict() for f in run.fallbacks],
        "n_fallbacks": len(run.fallbacks),
        "n_unsafe_fallbacks": sum(1 for f in run.fallbacks if f.unsafe),
        "min_clearance": run.min_clearance,
        "collision": run.collision,
        "arrived": run.arrived,
        "t_arrival_planned": run.t_arrival_planned,
        "t_arrival": run.t_arrival,
        "end_error": run.end_error,
        "max_abs_phi": run.max_abs_phi,
        "max_abs_u2": run.max_abs_u2,
        "verifier_disagreements": run.verifier_disagreements,
        "wall_time_s": time.perf_counter() - started,
        "host": platform.node(),
        "versions": package_versions(),
        "commit": _commit(),
        **extra,
    }


def iter_records(
    suite: ComparisonSuite,
    *,
    solvers: Iterable[str] | None = None,
    done: Iterable[tuple[str, str]] = (),
    dt: float = 0.05,
) -> Iterator[dict[str, Any]]:
    """Yield one record per (case, solver) not in ``done``, in suite order, as each finishes."""
    names = tuple(solvers) if solvers is not None else suite.solvers
    skip = set(done)
    for case in suite.cases:
        for solver in names:
            if (case.name, solver) in skip:
                continue
            yield run_case(case, solver, dt=dt)


# ====================================================================== summary
def _quantile(values: Sequence[float], q: float) -> float | None:
    vals = [v for v in values if v is not None and math.isfinite(v)]
    return float(np.quantile(vals, q)) if vals else None


def _pkey(record: Mapping[str, Any]) -> tuple[str, int]:
    return str(record["scenario"]), int(record.get("free_coefficients", 1))


def summarize(records: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """Per-solver summary of comparison records (plain data).

    Per solver: ``scenarios``; ``first_feasible_rate`` (first plans ``ok`` and verified,
    over the scenarios whose first plan ``interval`` solved, if interval is present);
    ``call_feasible_rate`` (all planning calls ``ok`` and verified); ``cost_rel_best``
    (first-plan index / best over solvers on the same scenario: mean and max);
    ``socp_gap`` (relative gap ``(objective - lower_bound) / max(1, |objective|)`` of every
    call with both: median and max); ``replans`` and ``fallbacks`` (totals), ``unsafe``
    fallbacks, ``collisions``, ``arrived``; ``min_clearance`` (smallest over scenarios) and
    ``solve_ms`` (median, p95 over all calls); ``verifier_disagreements`` (total);
    ``free_coefficients`` (``p`` of the label); ``first_verified_all`` (first plans verified,
    over all its scenarios) and ``first_beyond_interval`` (scenarios whose first plan it
    solved and ``interval`` did not, when ``interval`` ran them).
    """
    by_scn: dict[str, dict[str, Mapping[str, Any]]] = {}
    for r in records:
        by_scn.setdefault(r["scenario"], {})[r["solver"]] = r
    solvers: list[str] = []
    for r in records:
        if r["solver"] not in solvers:
            solvers.append(r["solver"])
    # the best first-plan index per scenario among the labels with the same p (a p = 3 plan
    # may beat every p = 1 plan: it is compared with the other p = 3 plans)
    best: dict[tuple[str, int], float] = {}
    for scn, per in by_scn.items():
        for r in per.values():
            if r["first_verified"] and r["first_objective"] is not None:
                key = (scn, int(r.get("free_coefficients", 1)))
                best[key] = min(best.get(key, math.inf), r["first_objective"])
    rows = []
    for s in solvers:
        recs = [r for r in records if r["solver"] == s]
        base = [
            r
            for r in recs
            if "interval" not in by_scn[r["scenario"]]
            or by_scn[r["scenario"]]["interval"]["first_verified"]
        ]
        first_ok = [r for r in base if r["first_verified"]]
        calls = [c for r in recs for c in r["calls"]]
        ok_calls = [c for c in calls if c["verified"]]
        rel = [
            r["first_objective"] / best[_pkey(r)]
            if best[_pkey(r)] > 0
            else 1.0 + r["first_objective"] - best[_pkey(r)]
            for r in recs
            if r["first_verified"] and _pkey(r) in best and r["first_objective"] is not None
        ]
        gaps = [
            (c["objective"] - c["lower_bound"]) / max(1.0, abs(c["objective"]))
            for c in calls
            if c["objective"] is not None and c["lower_bound"] is not None and c["verified"]
        ]
        times = [c["solve_time_s"] * 1e3 for c in calls]
        beyond = [
            r
            for r in recs
            if r["first_verified"]
            and "interval" in by_scn[r["scenario"]]
            and not by_scn[r["scenario"]]["interval"]["first_verified"]
        ]
        rows.append(
            {
                "solver": s,
                "free_coefficients": int(recs[0].get("free_coefficients", 1)) if recs else 1,
                "scenarios": len(recs),
                "first_verified_all": sum(1 for r in recs if r["first_verified"]),
                "first_beyond_interval": len(beyond),
                "first_feasible_rate": len(first_ok) / len(base) if base else None,
                "first_feasible": len(first_ok),
                "first_eligible": len(base),
                "call_feasible_rate": len(ok_calls) / len(calls) if calls else None,
                "calls": len(calls),
                "cost_rel_best_mean": float(np.mean(rel)) if rel else None,
                "cost_rel_best_max": float(np.max(rel)) if rel else None,
                "gap_median": _quantile(gaps, 0.5),
                "gap_max": float(np.max(gaps)) if gaps else None,
                "replans": int(sum(r["n_replans"] for r in recs)),
                "fallbacks": int(sum(r["n_fallbacks"] for r in recs)),
                "unsafe_fallbacks": int(sum(r["n_unsafe_fallbacks"] for r in recs)),
                "collisions": int(sum(1 for r in recs if r["collision"])),
                "arrived": int(sum(1 for r in recs if r["arrived"])),
                "min_clearance": min(
                    (r["min_clearance"] for r in recs if r["min_clearance"] is not None),
                    default=None,
                ),
                "solve_ms_median": _quantile(times, 0.5),
                "solve_ms_p95": _quantile(times, 0.95),
                "verifier_disagreements": int(sum(r["verifier_disagreements"] for r in recs)),
            }
        )
    return {"scenarios": len(by_scn), "records": len(records), "solvers": rows}


def _fmt(value: Any, spec: str) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        width = int(spec.split(".")[0]) if spec[0].isdigit() else 1
        return "-".rjust(width)
    return format(value, spec)


def format_summary(summary: Mapping[str, Any]) -> str:
    """The summary as a fixed-width text table (one row per solver)."""
    head = (
        f"{'solver':<11}{'scen':>5}{'1st ok':>8}{'1st all':>8}{'>intv':>6}{'calls ok':>9}"
        f"{'cost/best':>10}{'max':>8}"
        f"{'gap med':>10}{'gap max':>10}{'replans':>8}{'fallb':>6}{'unsafe':>7}{'coll':>5}"
        f"{'min clr':>8}{'ms med':>8}{'ms p95':>8}{'disagr':>7}"
    )
    lines = [head, "-" * len(head)]
    for r in summary["solvers"]:
        lines.append(
            f"{r['solver']:<11}{r['scenarios']:>5}{_fmt(r['first_feasible_rate'], '8.3f')}"
            f"{r.get('first_verified_all', 0):>8}{r.get('first_beyond_interval', 0):>6}"
            f"{_fmt(r['call_feasible_rate'], '9.3f')}{_fmt(r['cost_rel_best_mean'], '10.5f')}"
            f"{_fmt(r['cost_rel_best_max'], '8.4f')}{_fmt(r['gap_median'], '10.2e')}"
            f"{_fmt(r['gap_max'], '10.2e')}{r['replans']:>8}{r['fallbacks']:>6}"
            f"{r['unsafe_fallbacks']:>7}{r['collisions']:>5}{_fmt(r['min_clearance'], '8.3f')}"
            f"{_fmt(r['solve_ms_median'], '8.2f')}{_fmt(r['solve_ms_p95'], '8.2f')}"
            f"{r['verifier_disagreements']:>7}"
        )
    return "\n".join(lines)
