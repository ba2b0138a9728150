"""``coverage-opt animate RUN --out FILE.gif``: animate a recorded run."""

from __future__ import annotations

import argparse

__all__ = ["register", "run", "load_run_document"]


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "animate",
        help="animate a recorded patrol run as a GIF",
        description=(
            "Draw a recorded run: the robot with its sensing circle, the obstacles (filled while "
            "sensed, outlined otherwise) and the covered area growing. RUN is the JSON written "
            "by `coverage-opt simulate --json`, or a run artifact of `coverage-opt run`."
        ),
    )
    p.add_argument("run_file", metavar="RUN", help="run document (JSON)")
    p.add_argument("--out", required=True, help="output GIF")
    p.add_argument("--frames", type=int, default=120, help="number of frames (default 120)")
    p.add_argument("--fps", type=int, default=12, help="frames per second (default 12)")
    p.add_argument("--dpi", type=int, default=80, help="resolution (default 80)")
    p.add_argument(
        "--no-progress", action="store_true", help="no progress on stderr (default: shown)"
    )
    p.set_defaults(func=run)


def load_run_document(path: str) -> dict:
    """Read a run document; a clear error when it is not one."""
    import json

    from coverage_opt.errors import InvalidParameterError

    try:
        with open(path) as fh:
            doc = json.load(fh)
    except FileNotFoundError as exc:
        raise InvalidParameterError(f"run file not found: {path}") from exc
    except json.JSONDecodeError as exc:
        raise InvalidParameterError(f"run file {path} is not JSON: {exc}") from exc
    if not isinstance(doc, dict) or "trajectory" not in doc or "obstacles" not in doc:
        raise InvalidParameterError(
            f"{path} is not a run document (expected the JSON of `coverage-opt simulate --json`)"
        )
    return doc


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from matplotlib.animation import PillowWriter

    from coverage_opt.commands._progress import StepProgress
    from coverage_opt.sim.animate import animate_run
    from coverage_opt.validate import integer_at_least

    fps = integer_at_least(args.fps, "--fps", 1)
    doc = load_run_document(args.run_file)
    fig, anim = animate_run(doc, frames=args.frames, interval_ms=int(1000 / fps))
    for ax in fig.axes:  # the map is in metres
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    bar = StepProgress(args.frames, f"animate {out.name}", "frames", enabled=not args.no_progress)
    anim.save(
        str(out),
        writer=PillowWriter(fps=fps),
        dpi=args.dpi,
        progress_callback=lambda i, n: bar.update(i + 1),
    )
    bar.close(args.frames)
    print(f"wrote {out} ({args.frames} frames, {args.frames / fps:.1f} s at {fps} fps)")
    return 0
