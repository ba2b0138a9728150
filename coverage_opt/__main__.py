"""Allow ``python -m coverage_opt``."""

from coverage_opt.cli import main

if __name__ == "__main__":
    raise SystemExit(main())
