"""Scenario files: strict TOML schemas -> a frozen :class:`Scenario` for segment and patrol runs.

In: a TOML file or dict. Out: a :class:`Scenario` (robot, planner, segment, obstacles, region,
coverage, patrol and simulation settings), every value checked against its schema with an error
that names the key, the expectation and the value given.
"""
