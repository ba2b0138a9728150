"""Scenario files (TOML): strict parsing into a :class:`Scenario`.

A scenario names the robot, optionally one segment (leg) to plan, planner settings and moving
obstacles::

    name = "straight-10m"
    [robot]
    wheelbase = 1.0        # l [m]
    wheel_radius = 0.15    # rho [m]
    radius = 0.6           # r0 [m], disk around the guide point
    max_steer = 0.7        # phi_max [rad]
    max_steer_rate = 1.5   # |u2| limit [rad/s] (default 1.5; inf = no limit)
    speed = 1.0            # nominal [m/s]
    [segment]
    start = [0.0, 0.0, 0.0]      # guide point x, y [m], theta [rad]
    goal = [10.0, 2.0, 0.3]
    duration = 12.0              # T [s]; default: rear-axle distance / speed
    start_steer = 0.0            # phi at the start [rad] (default 0)
    goal_steer = 0.0             # phi at the goal [rad] (default 0)
    [planner]
    index = "length"             # or "curvature"
    sample_period = 0.5          # Ts [s], used by re-planning
    samples = 200                # constraint samples per plan
    solver = "interval"          # a6 solver name (the solvers issue's registry)
    free_coefficients = 1        # p free coefficients of every leg (1 = the paper's a6)
    replan_objective = "track"   # re-plans track the plan being driven ("index": the paper)
    [[obstacles]]
    center = [5.0, 1.0]
    radius = 0.5
    velocity = [0.0, 0.0]        # [m/s]
    schedule = [[4.0, -0.3, 0.1]]  # from t = 4 s the velocity is (-0.3, 0.1)

The file is read with :mod:`tomllib` (no eval, no pickle) and validated against declarative
schemas (mappings from key to a field kind of :mod:`coverage_opt.scenario.schema`, with type,
bounds and default). Unknown keys, wrong types, missing required keys and out-of-range values
are :class:`~coverage_opt.errors.ScenarioError`\\ s naming the key, e.g.
``robot.max_steer: expected a number, got 'abc'``.

Extending the format (new sections, new keys): add the keys to a schema (or a new schema), add
an entry ``name -> Section(field, build)`` to :data:`SECTIONS` whose ``build`` turns the
validated values into keyword arguments of :class:`Scenario`, and add those (optional) fields to
:class:`Scenario`.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from coverage_opt.errors import CoverageOptError, ScenarioError
from coverage_opt.motion.chained import INDEX_ORDER, MAX_FREE_COEFFICIENTS
from coverage_opt.motion.vehicle import Vehicle
from coverage_opt.scenario.schema import (
    Boolean,
    Integer,
    Number,
    Rows,
    String,
    Table,
    Tables,
    Vector,
    got,
    validate_table,
)
from coverage_opt.trajectory.obstacles import Obstacle
from coverage_opt.trajectory.problem import MAX_PROBLEM_ENTRIES
from coverage_opt.trajectory.solvers import SOLVER_NAMES
from coverage_opt.types import Pose

__all__ = [
    "MAX_PLANNER_SAMPLES",
    "MAX_RANDOM_OBSTACLES",
    "Section",
    "SECTIONS",
    "ROBOT_SCHEMA",
    "SCENARIO_ROBOT_SCHEMA",
    "SEGMENT_SCHEMA",
    "PLANNER_SCHEMA",
    "OBSTACLE_SCHEMA",
    "REGION_SCHEMA",
    "COVERAGE_SCHEMA",
    "PATROL_SCHEMA",
    "SIMULATION_SCHEMA",
    "RANDOM_OBSTACLES_SCHEMA",
    "RegionSpec",
    "CoverageSpec",
    "PatrolSpec",
    "PlannerSettings",
    "SegmentSpec",
    "Scenario",
    "load_scenario",
    "parse_scenario",
    "scenario_from_dict",
]


# ====================================================================== schemas
_POSE = ("x [m]", "y [m]", "theta [rad]")
_HALF_PI = 0.5 * math.pi
_DEFAULT_VEHICLE = Vehicle()

@dataclass(frozen=True, slots=True)
class RateLimit:
    """A steering-rate limit [rad/s]: a finite number > 0, or ``inf`` for *no* limit (``None``).

    The default is the vehicle's (:data:`coverage_opt.motion.vehicle.DEFAULT_MAX_STEER_RATE`);
    a scenario without a limit must say ``max_steer_rate = inf``.
    """

    default: Any = _DEFAULT_VEHICLE.max_steer_rate
    expected: str = "a number > 0 [rad/s], or inf for no limit"

    def parse(self, value: Any, path: str) -> float | None:
        if isinstance(value, float) and value == math.inf:
            return None
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ScenarioError(f"{path}: expected {self.expected}, got {got(value)}")
        out = float(value)
        if not (math.isfinite(out) and out > 0.0):
            raise ScenarioError(f"{path}: expected {self.expected}, got {value!r}")
        return out


ROBOT_SCHEMA: dict[str, Any] = {
    "wheelbase": Number(_DEFAULT_VEHICLE.wheelbase, gt=0.0, unit="[m]"),
    "wheel_radius": Number(_DEFAULT_VEHICLE.wheel_radius, gt=0.0, unit="[m]"),
    "radius": Number(_DEFAULT_VEHICLE.radius, ge=0.0, unit="[m]"),
    "max_steer": Number(_DEFAULT_VEHICLE.max_steer, gt=0.0, lt=_HALF_PI, unit="[rad]"),
    "max_steer_rate": RateLimit(),
    "speed": Number(_DEFAULT_VEHICLE.speed, gt=0.0, unit="[m/s]"),
}
"""``[robot]``: the :class:`~coverage_opt.motion.vehicle.Vehicle` (all keys optional)."""

SCENARIO_ROBOT_SCHEMA: dict[str, Any] = {
    **ROBOT_SCHEMA,
    # patrol scenarios (issue 7): not part of the Vehicle
    "sensing_radius": Number(None, gt=0.0, unit="[m]"),
    "start": Vector(3, None, names=_POSE),
}
"""``[robot]`` of a scenario file: :data:`ROBOT_SCHEMA` plus the patrol keys
``sensing_radius`` (``R_m`` [m]) and ``start`` (start pose)."""

SEGMENT_SCHEMA: dict[str, Any] = {
    "start": Vector(3, names=_POSE),
    "goal": Vector(3, names=_POSE),
    "duration": Number(None, gt=0.0, unit="[s]"),
    "start_steer": Number(0.0, gt=-_HALF_PI, lt=_HALF_PI, unit="[rad]"),
    "goal_steer": Number(0.0, gt=-_HALF_PI, lt=_HALF_PI, unit="[rad]"),
}
"""``[segment]``: one leg between two guide-point poses."""

MAX_PLANNER_SAMPLES = 100_000
"""Largest ``planner.samples`` (constraint samples per plan; every re-plan allocates arrays of
samples x obstacles)."""

MAX_RANDOM_OBSTACLES = 10_000
"""Largest ``obstacles.random.count``."""

PLANNER_SCHEMA: dict[str, Any] = {
    "index": String("length", choices=tuple(INDEX_ORDER)),
    "sample_period": Number(0.5, gt=0.0, unit="[s]"),
    "samples": Integer(200, ge=3, le=MAX_PLANNER_SAMPLES),
    "solver": String("interval", choices=SOLVER_NAMES),
    "free_coefficients": Integer(1, ge=1, le=MAX_FREE_COEFFICIENTS),
    "replan_objective": String("track", choices=("track", "index")),
}
"""``[planner]``: performance index, re-planning period ``Ts``, constraint samples (at most
:data:`MAX_PLANNER_SAMPLES`), solver (a name of the solver registry), free coefficients ``p`` of
every leg, what a re-plan minimises."""

OBSTACLE_SCHEMA: dict[str, Any] = {
    "center": Vector(2, names=("x [m]", "y [m]")),
    "radius": Number(ge=0.0, unit="[m]"),
    "velocity": Vector(2, (0.0, 0.0), names=("vx [m/s]", "vy [m/s]")),
    "schedule": Rows(3, (), names=("t [s]", "vx [m/s]", "vy [m/s]")),
}
"""One ``[[obstacles]]`` entry: a disk with piecewise-constant velocity."""


# ====================================================================== values
@dataclass(frozen=True, slots=True)
class PlannerSettings:
    """Planner settings of a scenario.

    Attributes
    ----------
    index : {"length", "curvature"}
        Performance index of the free coefficient (method notes §5).
    sample_period : float
        Re-planning period ``Ts`` [s].
    samples : int
        Constraint samples per plan.
    solver : str
        Name of the a6 solver (one of :data:`coverage_opt.trajectory.solvers.SOLVER_NAMES`).
    free_coefficients : int
        ``p`` free coefficients of every leg's family (1 = the paper's ``a6``; ``interval``
        needs 1).
    replan_objective : {"track", "index"}
        What a re-plan minimises: the deviation from the plan being driven (default; no
        deferral of curvature to the leg's end) or the plain index (the paper's recursion).
    """

    index: str = "length"
    sample_period: float = 0.5
    samples: int = 200
    solver: str = "interval"
    free_coefficients: int = 1
    replan_objective: str = "track"


@dataclass(frozen=True, slots=True)
class SegmentSpec:
    """One leg of a scenario: start and goal guide-point poses, optional duration and steering.

    Attributes
    ----------
    start, goal : Pose
        World guide-point poses.
    duration : float or None
        ``T`` [s]; ``None`` = rear-axle distance / nominal speed.
    start_steer, goal_steer : float
        Steering angles at both ends [rad].
    """

    start: Pose
    goal: Pose
    duration: float | None = None
    start_steer: float = 0.0
    goal_steer: float = 0.0


# ---------------------------------------------------------------- patrol scenarios (issue 7)
@dataclass(frozen=True, slots=True)
class RegionSpec:
    """The validated ``[region]`` table: a polygon (with holes) or a GeoJSON file.

    The :class:`~coverage_opt.cover.region.Region` itself is built by
    :func:`coverage_opt.sim.simulation.patrol_config` (validation of the geometry happens there).

    Attributes
    ----------
    polygon : tuple of (x, y) or None
        Exterior vertices [m].
    holes : tuple of rings
        Interior rings [m].
    geojson : str or None
        Path of a GeoJSON file with one Polygon feature (relative to the scenario file).
    """

    polygon: tuple[tuple[float, ...], ...] | None = None
    holes: tuple[tuple[tuple[float, ...], ...], ...] = ()
    geojson: str | None = None


@dataclass(frozen=True, slots=True)
class CoverageSpec:
    """The ``[coverage]`` table: disk radius ``R_c`` [m], cover mode and the centres' inset [m]
    (``None``: :func:`coverage_opt.sim.config.default_inset` for smooth waypoint states)."""

    radius: float
    mode: str = "certified"
    inset: float | None = None


@dataclass(frozen=True, slots=True)
class PatrolSpec:
    """The ``[patrol]`` table: patrol mode, whether the route closes, the waypoint states
    (``"smooth"`` or ``"paper"``), how far [m] the guide point may leave the region and the
    route repair's via paths (``"dubins"`` or ``"cc"``)."""

    mode: str = "complete"
    closed: bool = False
    waypoint_states: str = "smooth"
    margin: float = 0.0
    via_paths: str = "dubins"


@dataclass(frozen=True, slots=True)
class _Rings:
    """An array of rings, each an array of ``[x, y]`` rows (``[region].holes``)."""

    default: Any = ()

    @property
    def expected(self) -> str:
        return "an array of rings, each an array of [x, y] rows"

    def parse(self, value: Any, path: str) -> tuple[tuple[tuple[float, ...], ...], ...]:
        if not isinstance(value, list):
            raise ScenarioError(f"{path}: expected {self.expected}, got {got(value)}")
        rows = Rows(2, names=("x [m]", "y [m]"))
        return tuple(rows.parse(ring, f"{path}[{i}]") for i, ring in enumerate(value))


REGION_SCHEMA: dict[str, Any] = {
    "polygon": Rows(2, None, names=("x [m]", "y [m]")),
    "holes": _Rings(),
    "geojson": String(None),
}
"""``[region]``: exactly one of ``polygon`` (with optional ``holes``) or ``geojson``."""

COVERAGE_SCHEMA: dict[str, Any] = {
    "radius": Number(gt=0.0, unit="[m]"),
    "mode": String("certified", choices=("paper", "certified", "min")),
    "inset": Number(None, ge=0.0, unit="[m]"),
}
"""``[coverage]``: disk radius ``R_c``, cover mode, and ``inset``: the disk centres (waypoints)
stay at least this far inside the region (``certified`` mode; default: half the wheelbase plus
half the turning radius, at most ``R_c / 2``, for smooth waypoint states, 0 for the paper's)."""

PATROL_SCHEMA: dict[str, Any] = {
    "mode": String("complete", choices=("complete", "paper", "lanes")),
    "closed": Boolean(False),
    "waypoint_states": String("smooth", choices=("smooth", "paper")),
    "margin": Number(0.0, ge=0.0, unit="[m]"),
    "via_paths": String("dubins", choices=("dubins", "cc")),
}
"""``[patrol]``: patrol mode, whether the route returns to its start, ``waypoint_states``
(``"smooth"``: heading and steering of every waypoint chosen over the route; ``"paper"``: the
seed's bisector headings and zero steering), ``margin``: how far the guide point may leave
the region [m] (default 0), and ``via_paths``: the paths the route's repair lays via poses
along (``"dubins"``, default; ``"cc"``: continuous-curvature paths first, shorter routes at
1.5-2 turning radii, later certified coverage and a slower route search, docs/trajectory.md)."""

SIMULATION_SCHEMA: dict[str, Any] = {
    "dt": Number(0.05, gt=0.0, unit="[s]"),
    "max_time": Number(3600.0, gt=0.0, unit="[s]"),
    "max_revisits": Integer(3, ge=0),
    "position_noise": Number(0.0, ge=0.0, unit="[m]"),
    "velocity_noise": Number(0.0, ge=0.0, unit="[m/s]"),
    "max_start_offset": Number(1.2, gt=0.0, lt=_HALF_PI, unit="[rad]"),
    "max_goal_offset": Number(1.2, gt=0.0, lt=_HALF_PI, unit="[rad]"),
    "turn_radius_factor": Number(3.0, gt=0.0),
    "reach_tolerance": Number(0.05, gt=0.0, unit="[m]"),
    "revisit_delay": Number(30.0, gt=0.0, unit="[s]"),
    "fallback": String("tree", choices=("tree", "primitives")),
    "turn_margin": Number(0.1, ge=0.0, unit="[m]"),
    "sweep_up": Integer(2, ge=0, le=10),
    "sense_period": Number(0.1, ge=0.0, unit="[s]"),
    "change_threshold": Number(0.15, gt=0.0, unit="[m/s]"),
}
"""``[simulation]``: options of :class:`coverage_opt.sim.config.SimulationOptions`."""

RANDOM_OBSTACLES_SCHEMA: dict[str, Any] = {
    "count": Integer(ge=0, le=MAX_RANDOM_OBSTACLES),
    "radius": Vector(2, (0.3, 0.8), names=("min [m]", "max [m]")),
    "speed": Vector(2, (0.0, 0.5), names=("min [m/s]", "max [m/s]")),
    "mean_change": Number(10.0, gt=0.0, unit="[s]"),
    "margin": Number(5.0, ge=0.0, unit="[m]"),
    "clear_start": Number(2.0, ge=0.0, unit="[m]"),
    "seed": Integer(0, ge=0),
}
"""``[obstacles.random]``: seeded random movers
(:class:`coverage_opt.sim.world.RandomObstacleSpec`)."""


@dataclass(frozen=True, slots=True)
class _ObstacleTables:
    """``[[obstacles]]`` entries and an optional ``[obstacles.random]`` table.

    TOML attaches ``[obstacles.random]`` written after ``[[obstacles]]`` entries to the last
    entry; written alone it makes ``obstacles`` a table. Both forms are accepted; the value is
    ``(explicit entries, random table or None)``.
    """

    default: Any = ((), None)

    @property
    def expected(self) -> str:
        return "[[obstacles]] tables and/or an [obstacles.random] table"

    def parse(self, value: Any, path: str) -> tuple[tuple[dict[str, Any], ...], Any]:
        random = None
        if isinstance(value, dict):
            extra = set(value) - {"random"}
            if extra:
                raise ScenarioError(
                    f"{path}: expected an array of tables, got a table (only [obstacles.random] "
                    f"may be a table; found key {sorted(extra)[0]!r})"
                )
            entries: list[Any] = []
            random = value.get("random")
        elif isinstance(value, list):
            entries = list(value)
            if entries and isinstance(entries[-1], dict) and "random" in entries[-1]:
                last = dict(entries[-1])
                random = last.pop("random")
                entries[-1] = last
        else:
            raise ScenarioError(f"{path}: expected {self.expected}, got {got(value)}")
        explicit = Tables(OBSTACLE_SCHEMA).parse(entries, path)
        spec = None
        if random is not None:
            spec = validate_table(random, RANDOM_OBSTACLES_SCHEMA, f"{path}.random")
            lo, hi = spec["radius"]
            if not (0.0 <= lo <= hi):
                raise ScenarioError(
                    f"{path}.random.radius: expected 0 <= min <= max, got {list(spec['radius'])}"
                )
            lo, hi = spec["speed"]
            if not (0.0 <= lo <= hi):
                raise ScenarioError(
                    f"{path}.random.speed: expected 0 <= min <= max, got {list(spec['speed'])}"
                )
        return explicit, spec


@dataclass(frozen=True, slots=True)
class Scenario:
    """A parsed, validated scenario.

    Attributes
    ----------
    name : str
    vehicle : Vehicle
    planner : PlannerSettings
    segment : SegmentSpec or None
        The ``[segment]`` table, if present.
    obstacles : tuple of Obstacle
    source : str or None
        Path of the file it was read from.
    region : RegionSpec or None
        Patrol scenarios: the ``[region]`` table.
    coverage : CoverageSpec or None
        Patrol scenarios: ``[coverage]``.
    patrol : PatrolSpec
        Patrol scenarios: ``[patrol]``.
    simulation : dict
        Patrol scenarios: the validated ``[simulation]`` table (options of
        :class:`coverage_opt.sim.config.SimulationOptions`).
    random_obstacles : dict or None
        Patrol scenarios: the validated ``[obstacles.random]`` table.
    sensing_radius : float
        ``robot.sensing_radius`` ``R_m`` [m] (``inf`` when absent).
    start : Pose or None
        ``robot.start``.
    """

    name: str
    vehicle: Vehicle = field(default_factory=Vehicle)
    planner: PlannerSettings = field(default_factory=PlannerSettings)
    segment: SegmentSpec | None = None
    obstacles: tuple[Obstacle, ...] = ()
    source: str | None = None
    region: RegionSpec | None = None
    coverage: CoverageSpec | None = None
    patrol: PatrolSpec = field(default_factory=lambda: PatrolSpec())
    simulation: dict[str, Any] = field(default_factory=dict)
    random_obstacles: dict[str, Any] | None = None
    sensing_radius: float = math.inf
    start: Pose | None = None

    @property
    def is_patrol(self) -> bool:
        """True for a patrol scenario (a ``[region]`` table)."""
        return self.region is not None


# ====================================================================== sections
@dataclass(frozen=True, slots=True)
class Section:
    """One top-level key of a scenario: its field and a builder of :class:`Scenario` kwargs.

    ``build(value, path)`` receives the validated value (``None`` when an optional section is
    absent and its default is ``None``) and returns keyword arguments for :class:`Scenario`.
    """

    field: Any
    build: Callable[[Any, str], dict[str, Any]]


def _wrap(path: str, make: Callable[[], Any]) -> Any:
    """Run a constructor; re-raise its parameter errors as ScenarioErrors naming ``path``."""
    try:
        return make()
    except ScenarioError:
        raise
    except CoverageOptError as exc:
        raise ScenarioError(f"{path}: {exc}") from exc


def _build_name(value: Any, path: str) -> dict[str, Any]:
    return {} if value is None else {"name": value}


def _build_robot(value: dict[str, Any], path: str) -> dict[str, Any]:
    value = dict(value)
    sensing = value.pop("sensing_radius")
    start = value.pop("start")
    out: dict[str, Any] = {"vehicle": _wrap(path, lambda: Vehicle(**value))}
    out["sensing_radius"] = math.inf if sensing is None else sensing
    out["start"] = None if start is None else _wrap(f"{path}.start", lambda: Pose(*start))
    return out


def _build_segment(value: dict[str, Any] | None, path: str) -> dict[str, Any]:
    if value is None:
        return {}
    spec = _wrap(
        path,
        lambda: SegmentSpec(
            start=Pose(*value["start"]),
            goal=Pose(*value["goal"]),
            duration=value["duration"],
            start_steer=value["start_steer"],
            goal_steer=value["goal_steer"],
        ),
    )
    return {"segment": spec}


def _build_planner(value: dict[str, Any], path: str) -> dict[str, Any]:
    return {"planner": PlannerSettings(**value)}


def _build_obstacles(value: tuple[Any, Any], path: str) -> dict[str, Any]:
    entries, random = value
    def obstacle(o: dict[str, Any]) -> Callable[[], Obstacle]:
        return lambda: Obstacle(o["center"], o["radius"], o["velocity"], o["schedule"])

    obstacles = tuple(_wrap(f"{path}[{i}]", obstacle(o)) for i, o in enumerate(entries))
    return {"obstacles": obstacles, "random_obstacles": random}


def _build_region(value: dict[str, Any] | None, path: str) -> dict[str, Any]:
    if value is None:
        return {}
    if (value["polygon"] is None) == (value["geojson"] is None):
        raise ScenarioError(f"{path}: expected exactly one of 'polygon' or 'geojson'")
    if value["geojson"] is not None and value["holes"]:
        raise ScenarioError(f"{path}.holes: only with 'polygon' (a GeoJSON polygon has its own)")
    if value["polygon"] is not None and len(value["polygon"]) < 3:
        raise ScenarioError(
            f"{path}.polygon: expected at least 3 vertices, got {len(value['polygon'])}"
        )
    return {"region": RegionSpec(value["polygon"], value["holes"], value["geojson"])}


def _build_coverage(value: dict[str, Any] | None, path: str) -> dict[str, Any]:
    return {} if value is None else {"coverage": CoverageSpec(**value)}


def _build_patrol(value: dict[str, Any], path: str) -> dict[str, Any]:
    return {"patrol": PatrolSpec(**value)}


def _build_simulation(value: dict[str, Any], path: str) -> dict[str, Any]:
    return {"simulation": dict(value)}


SECTIONS: dict[str, Section] = {
    "name": Section(String(None), _build_name),
    "robot": Section(Table(SCENARIO_ROBOT_SCHEMA, {}), _build_robot),
    "segment": Section(Table(SEGMENT_SCHEMA, None), _build_segment),
    "planner": Section(Table(PLANNER_SCHEMA, {}), _build_planner),
    "obstacles": Section(_ObstacleTables(), _build_obstacles),
    # patrol scenarios (issue 7)
    "region": Section(Table(REGION_SCHEMA, None), _build_region),
    "coverage": Section(Table(COVERAGE_SCHEMA, None), _build_coverage),
    "patrol": Section(Table(PATROL_SCHEMA, {}), _build_patrol),
    "simulation": Section(Table(SIMULATION_SCHEMA, {}), _build_simulation),
}
"""Top-level keys of a scenario file, in the order they are built."""


def scenario_from_dict(
    data: Mapping[str, Any], *, default_name: str = "scenario", source: str | None = None
) -> Scenario:
    """Validate a parsed TOML document and build the :class:`Scenario`.

    Parameters
    ----------
    data : mapping
        The document as returned by :func:`tomllib.loads`.
    default_name : str
        Name used when the document has no ``name`` (e.g. the file stem).
    source : str, optional
        Where the document came from (kept in :attr:`Scenario.source`).

    Raises
    ------
    ScenarioError
        Naming the offending key.
    """
    top = {key: section.field for key, section in SECTIONS.items()}
    values = validate_table(dict(data), top, "")
    kwargs: dict[str, Any] = {"name": default_name, "source": source}
    for key, section in SECTIONS.items():
        kwargs.update(section.build(values[key], key))
    samples = kwargs["planner"].samples
    movers = len(kwargs.get("obstacles", ())) + int(
        (kwargs.get("random_obstacles") or {}).get("count", 0)
    )
    if movers * samples > MAX_PROBLEM_ENTRIES:  # every re-plan allocates obstacles x samples
        raise ScenarioError(
            f"{movers} obstacles x planner.samples = {samples} exceeds the limit "
            f"MAX_PROBLEM_ENTRIES = {MAX_PROBLEM_ENTRIES:g} of one planning problem"
        )
    if kwargs.get("region") is not None:
        if kwargs.get("segment") is not None:
            raise ScenarioError("a patrol scenario ([region]) cannot also have a [segment] table")
        if kwargs.get("coverage") is None:
            raise ScenarioError("coverage: a patrol scenario ([region]) needs a [coverage] table")
    return Scenario(**kwargs)


def parse_scenario(
    text: str, *, default_name: str = "scenario", source: str | None = None
) -> Scenario:
    """Parse scenario TOML text (see :func:`scenario_from_dict`).

    Raises
    ------
    ScenarioError
        On invalid TOML or an invalid scenario.
    """
    where = source or "<string>"
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{where}: invalid TOML: {exc}") from exc
    except RecursionError as exc:
        raise ScenarioError(f"{where}: TOML nested too deeply to read") from exc
    return scenario_from_dict(data, default_name=default_name, source=source)


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario file; the name defaults to the file stem.

    Raises
    ------
    ScenarioError
        If the file cannot be read, is not valid TOML, or is not a valid scenario.
    """
    from coverage_opt.fileio import read_text

    p = Path(path)
    text = read_text(p, "scenario file", error=ScenarioError)
    try:
        return parse_scenario(text, default_name=p.stem, source=str(p))
    except ScenarioError as exc:
        message = str(exc)
        if not message.startswith(str(p)):
            message = f"{p}: {message}"
        raise ScenarioError(message) from exc
