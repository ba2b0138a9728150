"""coverage_opt: coverage patrol planning for a car-like robot among moving obstacles.

Pipeline (one module per stage; value types flow between them):

1. cover   -- region -> minimum-area rectangle -> hexagonal disk cover + exact certificate;
2. patrol  -- disk centres -> spiral patrol path with headings;
3. chained -- chained-form one-parameter polynomial legs (vehicle model in ``vehicle``);
4. trajectory -- one problem description, three a6 solvers (interval, ipopt, socp), a verifier;
5. experiments -- runner, report.

``import coverage_opt`` stays light: casadi, cvxpy and matplotlib are imported lazily.
"""

from __future__ import annotations

__version__ = "0.1.0"

__all__ = ["__version__"]
