"""Scenario files: strict TOML schemas -> a frozen :class:`Scenario` for segment and patrol runs.

In: a TOML file or dict. Out: a :class:`Scenario` (robot, planner, segment, obstacles, region,
coverage, patrol and simulation settings), every value checked against its schema with an error
that names the key, the expectation and the value given.

* :mod:`.schema` -- the generic declarative field kinds (:class:`Number`, :class:`Vector`,
  :class:`Table`, ...) and :func:`validate_table`; no dependency on any stage.
* :mod:`.spec` -- the scenario's schemas and sections, :class:`Scenario` and the parse/load
  functions.
"""

from __future__ import annotations

from coverage_opt.scenario.schema import (
    REQUIRED,
    Boolean,
    Integer,
    Number,
    Rows,
    String,
    Table,
    Tables,
    Vector,
    validate_table,
)
from coverage_opt.scenario.spec import (
    SECTIONS,
    CoverageSpec,
    PatrolSpec,
    PlannerSettings,
    RegionSpec,
    Scenario,
    Section,
    SegmentSpec,
    load_scenario,
    parse_scenario,
    scenario_from_dict,
)

__all__ = [
    "REQUIRED",
    "Boolean",
    "Integer",
    "Number",
    "Rows",
    "String",
    "Table",
    "Tables",
    "Vector",
    "validate_table",
    "SECTIONS",
    "CoverageSpec",
    "PatrolSpec",
    "PlannerSettings",
    "RegionSpec",
    "Scenario",
    "Section",
    "SegmentSpec",
    "load_scenario",
    "parse_scenario",
    "scenario_from_dict",
]
