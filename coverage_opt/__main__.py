"""Allow ``python -m coverage_opt``."""

from coverage_opt.cli import main

raise SystemExit(main())
