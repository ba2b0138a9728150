"""Configuration records of the closed-loop patrol simulation.

:class:`SimulationOptions` holds the knobs of the closed loop (the ``[simulation]`` scenario
table: output sample period, time limit, revisits, leg-geometry offsets and turning radius,
reach tolerance, revisit delay, sensor noise); :class:`PatrolConfig` holds everything a run
needs (region, cover, patrol, robot, planner, movers, seed, options), built from a patrol
scenario by :func:`coverage_opt.sim.simulation.patrol_config`. Both are plain frozen records,
below the leg executor (:mod:`coverage_opt.sim.legs`), the patrol loop
(:mod:`coverage_opt.sim.patrol_loop`) and :func:`coverage_opt.sim.simulation.simulate`, which read
them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from coverage_opt.errors import InvalidParameterError, LimitError
from coverage_opt.motion.vehicle import Vehicle
from coverage_opt.trajectory.obstacles import Obstacle
from coverage_opt.types import Pose

if TYPE_CHECKING:
    from coverage_opt.cover.modes import Mode
    from coverage_opt.patrol.common import PatrolMode

__all__ = ["SimulationOptions", "PatrolConfig", "MAX_SIMULATION_SAMPLES", "default_inset"]

MAX_SIMULATION_SAMPLES = 20_000_000
"""Largest ``max_time / dt``: the executed trajectory of a run that uses all of ``max_time``
(each sample holds a state and inputs, ~100 bytes with the records)."""


@dataclass(frozen=True, slots=True)
class SimulationOptions:
    """Knobs of the closed-loop simulation (the ``[simulation]`` scenario table).

    Attributes
    ----------
    dt : float
        Output sample period of the executed trajectory [s].
    max_time : float
        Stop the run at this simulated time [s].
    max_revisits : int
        Attempts to reach a skipped waypoint again after the route (0 = never revisit).
    max_start_offset : float
        Largest heading offset from the direction to the goal a leg may start with [rad];
        larger offsets get turning arcs first.
    max_goal_offset : float
        Largest goal-heading offset from the leg direction [rad]; larger ones are replaced by
        the leg direction.
    turn_radius_factor : float
        Radius of the turning arcs in units of the minimum turning radius.
    reach_tolerance : float
        A waypoint counts as reached when the guide point ends within this distance [m].
    revisit_delay : float
        On a revisit, how long the re-planning loop may hold (wait for the blocking obstacle
        to move away) before giving up [s]; first attempts use the loop's default (the leg's
        duration).
    position_noise, velocity_noise : float
        Standard deviations of the sensor's measurement noise [m], [m/s].
    fallback : str
        The re-planning loop's fallback without a verified plan: ``"tree"`` (the safe fallback,
        :mod:`coverage_opt.trajectory.fallback`) or ``"primitives"`` (the escape library before
        issue 14), see :data:`coverage_opt.trajectory.replan.FALLBACKS`.
    sweep_up : int
        Rounds of sweep-up after a completed route whose executed path does not certify 100 %
        coverage (:mod:`coverage_opt.sim.sweep_up`; 0: none).
    turn_margin : float
        Added to every sensed obstacle's radius before the planner and the fallbacks see it
        [m] (default 0.1): a guard against a mover that changes velocity before the robot
        knows. An obstacle whose speed is at most ``v_max`` deviates from its constant-velocity
        prediction by at most ``2 v_max s`` within ``s`` seconds of a change; with the
        velocity-change trigger (``sense_period``) the robot knows within ``sense_period``, so
        ``2 v_max sense_period`` (0.08-0.1 m for the built-in movers, 0.4-0.5 m/s, at 0.1 s)
        covers the blind time of a change it detects; without the trigger it needs
        ``2 v_max Ts`` (0.4-0.5 m at Ts = 0.5 s). 0 plans against the bare prediction.
    sense_period : float
        While a verified plan or a step of the safe fallback is driven, the sensor is read
        every ``sense_period`` [s] (default 0.1); an obstacle whose measured velocity changed
        by more than ``change_threshold`` [m/s] since the plan ends the step and the loop
        re-plans at once (0: re-plan only every ``Ts``, the paper's loop). See
        :func:`coverage_opt.trajectory.replan.run_replanning`.
    change_threshold : float
        The velocity-change trigger's threshold [m/s]; keep it well above the sensor's
        velocity noise (the difference of two readings has ``sqrt(2) velocity_noise`` per
        axis: 0.15 m/s is 5.3 of those at the built-in scenarios' 0.02 m/s). A change below
        it moves the obstacle off its prediction by at most ``change_threshold Ts`` per
        sampling period (0.075 m).
    """

    dt: float = 0.05
    max_time: float = 3600.0
    max_revisits: int = 3
    max_start_offset: float = 1.2
    max_goal_offset: float = 1.2
    turn_radius_factor: float = 3.0
    reach_tolerance: float = 0.05
    revisit_delay: float = 30.0
    position_noise: float = 0.0
    velocity_noise: float = 0.0
    fallback: str = "tree"
    turn_margin: float = 0.1
    sweep_up: int = 2
    sense_period: float = 0.1
    change_threshold: float = 0.15

    def __post_init__(self) -> None:
        if self.fallback not in ("tree", "primitives"):
            raise InvalidParameterError(
                f"simulation.fallback must be 'tree' or 'primitives', got {self.fallback!r}"
            )
        for name in ("dt", "max_time", "turn_radius_factor", "reach_tolerance", "revisit_delay"):
            v = float(getattr(self, name))
            if not (math.isfinite(v) and v > 0.0):
                raise InvalidParameterError(f"simulation.{name} must be finite and > 0, got {v!r}")
        rounds = self.sweep_up
        if isinstance(rounds, bool) or not isinstance(rounds, int) or rounds < 0:
            raise InvalidParameterError(
                f"simulation.sweep_up must be an integer >= 0 (rounds), got {self.sweep_up!r}"
            )
        if not (math.isfinite(float(self.sense_period)) and float(self.sense_period) >= 0.0):
            raise InvalidParameterError(
                f"simulation.sense_period must be finite and >= 0 [s], got {self.sense_period!r}"
            )
        if not (
            math.isfinite(float(self.change_threshold)) and float(self.change_threshold) > 0.0
        ):
            raise InvalidParameterError(
                "simulation.change_threshold must be finite and > 0 [m/s], got "
                f"{self.change_threshold!r}"
            )
        if not (math.isfinite(float(self.turn_margin)) and float(self.turn_margin) >= 0.0):
            raise InvalidParameterError(
                f"simulation.turn_margin must be finite and >= 0 [m], got {self.turn_margin!r}"
            )
        for name in ("max_start_offset", "max_goal_offset"):
            v = float(getattr(self, name))
            if not (0.0 < v < 0.5 * math.pi):
                raise InvalidParameterError(f"simulation.{name} must lie in (0, pi/2), got {v!r}")
        if isinstance(self.max_revisits, bool) or int(self.max_revisits) != self.max_revisits:
            raise InvalidParameterError(
                f"simulation.max_revisits must be an integer >= 0, got {self.max_revisits!r}"
            )
        if self.max_revisits < 0:
            raise InvalidParameterError(
                f"simulation.max_revisits must be >= 0, got {self.max_revisits}"
            )
        samples = self.max_time / self.dt  # checked before any trajectory is allocated
        if samples > MAX_SIMULATION_SAMPLES:
            raise LimitError(
                f"simulation.max_time / simulation.dt = {samples:.3g} trajectory samples exceeds "
                f"the limit MAX_SIMULATION_SAMPLES = {MAX_SIMULATION_SAMPLES:g} (use a larger dt "
                "or a shorter max_time)"
            )


@dataclass(frozen=True, slots=True)
class PatrolConfig:
    """Everything a closed-loop patrol run needs (built from a patrol scenario).

    Attributes
    ----------
    name : str
    region : Region
        The region ``Omega`` (:class:`coverage_opt.cover.region.Region`).
    coverage_radius : float
        ``R_c`` [m].
    cover_mode : {"paper", "certified", "min"}
    patrol_mode : {"complete", "paper", "lanes"}
        ``"lanes"``: the lane patrol of :func:`coverage_opt.patrol.lanes.plan_lanes`.
    closed : bool
        Return to the start at the end.
    vehicle : Vehicle
    start : Pose or None
        Robot start pose (guide point); ``None`` = the patrol's first waypoint.
    sensing_radius : float
        ``R_m`` [m] (``inf`` = every obstacle known).
    index : {"length", "curvature"}
        Performance index of ``a6``.
    sample_period : float
        Re-planning period ``Ts`` [s].
    samples : int
        Constraint samples per plan.
    solver : str
        ``"interval"``, ``"ipopt"`` or ``"socp"``.
    obstacles : tuple of Obstacle
        Explicit obstacles.
    random_obstacles : RandomObstacleSpec or None
        Random movers, drawn from the run's seed.
    seed : int
        Seed of the random movers and of the measurement noise.
    options : SimulationOptions
    waypoint_states : {"smooth", "paper"}
        ``"smooth"`` (default): heading and steering of every waypoint chosen over the whole
        route (:func:`coverage_opt.motion.route.route_states`), continuous-curvature approach
        legs (:func:`coverage_opt.motion.route.connect`); ``"paper"``: the patrol's bisector
        headings, zero steering at every waypoint and the Dubins approach arcs of
        :func:`coverage_opt.sim.legs.approach_poses`, as the seed (the reproduction).
    margin : float
        How far the guide point may leave ``Omega`` [m] (default 0: never); the route's states
        and approach legs are chosen inside ``Omega`` grown by it.
    cover_inset : float or None
        Keep the disk centres (waypoints) at least this far inside ``Omega`` [m]
        (``certified`` cover mode); ``None`` (default): :func:`default_inset` for ``"smooth"``,
        0 for ``"paper"``.
    free_coefficients : int
        Free coefficients ``p`` of the polynomial family per plan (``[planner]``, passed to the
        re-planning loop when not 1).
    via_paths : {"dubins", "cc"}
        ``[patrol] via_paths``: the paths along which the route's repair lays via poses on legs
        it cannot make feasible (``"dubins"``, default; ``"cc"``: continuous-curvature paths of
        :mod:`coverage_opt.motion.cc_turns` first, ``RouteContext(cc_vias=True)``).
    """

    name: str
    region: Any
    coverage_radius: float
    vehicle: Vehicle = field(default_factory=Vehicle)
    cover_mode: Mode = "certified"
    patrol_mode: PatrolMode = "complete"
    closed: bool = False
    start: Pose | None = None
    sensing_radius: float = math.inf
    index: str = "length"
    sample_period: float = 0.5
    samples: int = 200
    solver: str = "interval"
    obstacles: tuple[Obstacle, ...] = ()
    random_obstacles: Any = None
    seed: int = 0
    options: SimulationOptions = field(default_factory=SimulationOptions)
    waypoint_states: str = "smooth"
    margin: float = 0.0
    cover_inset: float | None = None
    free_coefficients: int = 1
    via_paths: str = "dubins"

    def __post_init__(self) -> None:
        from coverage_opt.motion.route import WAYPOINT_STATES
        from coverage_opt.validate import integer_at_least, nonnegative

        if self.waypoint_states not in WAYPOINT_STATES:
            raise InvalidParameterError(
                f"waypoint_states must be one of {WAYPOINT_STATES}, got {self.waypoint_states!r}"
            )
        object.__setattr__(self, "margin", nonnegative(self.margin, "patrol.margin", unit="m"))
        if self.via_paths not in ("dubins", "cc"):
            raise InvalidParameterError(
                f"patrol.via_paths must be 'dubins' or 'cc', got {self.via_paths!r}"
            )
        if self.cover_inset is not None:
            inset = nonnegative(self.cover_inset, "coverage.inset", unit="m")
            object.__setattr__(self, "cover_inset", inset)
        p = integer_at_least(self.free_coefficients, "planner.free_coefficients", 1)
        object.__setattr__(self, "free_coefficients", p)

    @property
    def inset(self) -> float:
        """The cover inset used [m]: ``cover_inset``, or :func:`default_inset` when ``None``."""
        if self.cover_inset is not None:
            return self.cover_inset
        if self.waypoint_states == "paper" or self.cover_mode != "certified":
            return 0.0
        return default_inset(self.vehicle, self.coverage_radius)


def default_inset(vehicle: Vehicle, coverage_radius: float) -> float:
    """Default distance [m] of the waypoints from ``∂Omega`` for smooth waypoint states.

    ``min(l / 2 + r_min / 2, R_c / 2)``: half the wheelbase (the guide point is ``l/2`` ahead
    of the rear axle, which swings outwards in a turn) plus half the minimum turning radius
    ``r_min`` (a turn through a waypoint bulges out by a fraction of the turning radius),
    capped at half the disk radius so that the cover does not need many more disks.

    Examples
    --------
    >>> round(default_inset(Vehicle(wheelbase=0.6, max_steer=0.7), 2.0), 3)
    0.656
    """
    half = 0.5 * vehicle.wheelbase + 0.5 * vehicle.min_turning_radius
    return float(min(half, 0.5 * float(coverage_radius)))
