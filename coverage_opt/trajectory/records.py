"""The records of one re-planned leg: what :func:`~coverage_opt.trajectory.replan.run_replanning`
returns.

Every planning call (first plan, re-plan, stretch attempt) is a :class:`ReplanRecord`, every
fallback decision a :class:`FallbackRecord`, every executed step ``[t0, t1]`` a
:class:`StepRecord`; the :class:`ReplanRun` holds them with the executed trajectory and its
clearance against the obstacles' true paths. Nothing is ever driven without a record saying why.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from coverage_opt.motion.frame import LegFrame
from coverage_opt.types import FloatArray

__all__ = [
    "ReplanRecord",
    "FallbackRecord",
    "ReplanRun",
    "StepRecord",
]


@dataclass(frozen=True, slots=True)
class ReplanRecord:
    """One planning call (a first plan, a re-plan or a stretch attempt).

    Attributes
    ----------
    t : float
        Planning instant [s].
    t_arrival : float
        Arrival time the plan was made for [s].
    status : str
        Solver status value.
    a6, alpha, objective, lower_bound : float or None
    solve_time_s, build_time_s : float
        Solver wall times [s] (``build_time_s``: backend build, 0 when cached).
    problem_time_s : float
        :func:`~coverage_opt.trajectory.problem.build_problem` wall time [s].
    verified : bool or None
        Verifier verdict on the answer (``None`` when there was no answer).
    verifier_disagrees : bool
        The solver reported success but the verifier rejected the answer.
    min_margin : float or None
        Verifier's rear-axle margin of the answer [m].
    side : str or None
        Side the answer took (``"low"``/``"high"``/``"free"``) relative to ``alpha_star``.
    driven : bool
        Whether this plan was executed.
    purpose : str
        ``"plan"`` (regular) or ``"stretch"`` (fallback attempt).
    trigger : str
        Why the loop planned at ``t``: ``"period"`` (the step of ``Ts`` ended, the leg began or
        a fallback step ended) or ``"change"`` (the velocity-change trigger ended the step
        early: an obstacle's measured velocity changed, see ``sense_period`` of
        :func:`~coverage_opt.trajectory.replan.run_replanning`).
    message : str
    sensed : tuple of int
        Indices of the obstacles the planner knew of (all, without a sensing model).
    coefficients : tuple of float or None
        Every normalised coefficient of the answer with ``p > 1`` free coefficients (``a6``
        and ``alpha`` are the first one); ``None`` for ``p = 1``.
    """

    t: float
    t_arrival: float
    status: str
    a6: float | None
    alpha: float | None
    objective: float | None
    lower_bound: float | None
    solve_time_s: float
    build_time_s: float
    problem_time_s: float
    verified: bool | None
    verifier_disagrees: bool
    min_margin: float | None
    side: str | None
    driven: bool
    purpose: str
    message: str
    sensed: tuple[int, ...] = ()
    trigger: str = "period"
    coefficients: tuple[float, ...] | None = None

    def to_dict(self) -> dict[str, Any]:
        """Plain dict for JSON (``coefficients`` only when there are several)."""
        out = {name: getattr(self, name) for name in self.__slots__}
        out["sensed"] = list(self.sensed)
        if self.coefficients is None:
            del out["coefficients"]
        else:
            out["coefficients"] = list(self.coefficients)
        return out


@dataclass(frozen=True, slots=True)
class FallbackRecord:
    """One fallback decision.

    Attributes
    ----------
    t : float
        When [s].
    kind : str
        ``"stretch"``, ``"hold"``, ``"straighten"``, ``"escape"``, ``"previous_plan"``,
        ``"hold_unsafe"``, ``"reframe"`` or ``"abort"``.
    t_arrival : float
        Arrival time after the decision [s].
    unsafe : bool
        True when the robot moves (or stays) without a verified safe plan (an escape: when the
        chosen primitive's predicted clearance is negative).
    detail : str
    data : dict or None
        Machine-readable decision data (``"escape"``: :meth:`.escape.EscapeDecision.to_dict`,
        every candidate primitive with its predicted clearance; ``"abort"`` of a leg that
        failed on the limits alone: ``{"reason": "limits"}``).
    """

    t: float
    kind: str
    t_arrival: float
    unsafe: bool
    detail: str
    data: dict[str, Any] | None = None

    def to_dict(self) -> dict[str, Any]:
        """Plain dict for JSON."""
        return {name: getattr(self, name) for name in self.__slots__}


@dataclass(frozen=True, slots=True)
class StepRecord:
    """One executed step ``[t0, t1]``.

    Attributes
    ----------
    t0, t1 : float
        Step interval [s].
    kind : str
        ``"plan"`` (verified plan driven), ``"hold"``, ``"straighten"``, ``"escape"``,
        ``"hold_unsafe"`` or ``"previous_plan"``.
    z_start : tuple of 4 floats
        Chained state (leg frame) of the executed state at ``t0``: the driven plan's boundary
        data (NaN where the state is outside the frame's chart, e.g. after an escape).
    z_planned_end : tuple of 4 floats
        Chained state the driven plan predicts at ``t1``.
    z_executed_end : tuple of 4 floats
        Chained state of the integrated model (12) at ``t1``.
    """

    t0: float
    t1: float
    kind: str
    z_start: tuple[float, float, float, float]
    z_planned_end: tuple[float, float, float, float]
    z_executed_end: tuple[float, float, float, float]


@dataclass(frozen=True, slots=True, eq=False)  # arrays: compared by identity
class ReplanRun:
    """Outcome of :func:`~coverage_opt.trajectory.replan.run_replanning`.

    Attributes
    ----------
    solver : str
    frame : LegFrame
        The first plan's leg frame.
    replans : tuple of ReplanRecord
    fallbacks : tuple of FallbackRecord
    trajectory : dict of numpy.ndarray
        Executed guide-point trajectory (world): ``t, x, y, theta, phi, u1, u2``; ``u`` are the
        inputs that produced it (held steps: zeros).
    min_clearance : float
        ``min |O(t) - O_i(t)| - (r0 + r_i)`` over the executed samples and the obstacles' true
        paths [m] (``inf`` without obstacles).
    clearance_by_obstacle : tuple of float
    collision : bool
        ``min_clearance < 0``.
    arrived : bool
        The run reached its (possibly delayed) arrival time.
    t_arrival_planned, t_arrival : float
        Original and final arrival times [s].
    end_error, end_heading_error : float
        Distance of the final guide point to the goal [m]; heading error [rad].
    max_abs_phi : float
        Largest executed ``|phi|`` [rad].
    max_deviation : float
        Largest distance between executed and planned guide point within driven steps [m].
    max_abs_u2 : float
        Largest executed steering rate ``|u2|`` [rad/s] (not constrained by the solvers).
    verifier_disagreements : int
        Number of plans the solver reported ``ok`` but the verifier rejected.
    steps : tuple of StepRecord
        The executed steps, in order (continuity checks).
    pieces : tuple of (t, states, inputs)
        The executed samples of every step, both step ends included.
    extras : dict
        ``final_frame`` (the leg frame at the end: differs from ``frame`` after a
        ``"reframe"``), ``escapes`` (number of escape steps).
    """

    solver: str
    frame: LegFrame
    replans: tuple[ReplanRecord, ...]
    fallbacks: tuple[FallbackRecord, ...]
    trajectory: dict[str, FloatArray]
    min_clearance: float
    clearance_by_obstacle: tuple[float, ...]
    collision: bool
    arrived: bool
    t_arrival_planned: float
    t_arrival: float
    end_error: float
    end_heading_error: float
    max_abs_phi: float
    max_deviation: float
    max_abs_u2: float
    verifier_disagreements: int
    steps: tuple[StepRecord, ...] = ()
    pieces: tuple[tuple[FloatArray, FloatArray, FloatArray], ...] = ()
    extras: dict[str, Any] = field(default_factory=dict)

    @property
    def n_replans(self) -> int:
        """Planning calls of kind ``"plan"``."""
        return sum(1 for r in self.replans if r.purpose == "plan")

    def solve_times(self) -> FloatArray:
        """Solver wall times of every planning call [s]."""
        return np.array([r.solve_time_s for r in self.replans], dtype=float)

    @property
    def problem(self) -> str | None:
        """The worst thing that happened, or ``None`` for a clean run.

        In order: ``"collision"``, ``"aborted"`` (arrival time never reached),
        ``"unsafe_fallback"`` (drove or held without a verified plan), ``"fallback"``.
        """
        if self.collision:
            return "collision"
        if not self.arrived:
            return "aborted"
        if any(f.unsafe for f in self.fallbacks):
            return "unsafe_fallback"
        if self.fallbacks:
            return "fallback"
        return None
