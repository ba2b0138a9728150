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
    p.add_argument("--frames", default="120", help="number of frames (default 120)")
    p.add_argument("--fps", default="12", help="frames per second (default 12)")
    p.add_argument("--dpi", default="80", help="resolution (default 80)")
    p.add_argument(
        "--max-memory", default=str(MAX_MEMORY_MB), metavar="MB",
        help="largest memory the frames of the GIF may take while it is built (they are kept "
        f"until the file is written; default {MAX_MEMORY_MB} MB)",
    )
    p.set_defaults(func=run)


MAX_MEMORY_MB = 2048
"""Default memory budget of the GIF's frames [MB] (``--max-memory``)."""

MAX_DPI = 2000
"""Largest ``--dpi``."""

FIGSIZE = (7.0, 6.0)
"""Size of the animation's figure [in]."""


def frame_memory(frames: int, dpi: int) -> int:
    """Bytes the GIF writer holds for ``frames`` frames at ``dpi`` (RGB frames kept until the
    file is written, plus one RGBA frame being rendered).

    Examples
    --------
    >>> frame_memory(120, 80) // 10**6  # the defaults: 120 frames of 560 x 480 pixels
    98
    """
    pixels = int(FIGSIZE[0] * dpi) * int(FIGSIZE[1] * dpi)
    return frames * pixels * 3 + pixels * 8


def load_run_document(path: str) -> dict:
    """Read a run document; a clear error when it is not one."""
    from coverage_opt.errors import InvalidParameterError
    from coverage_opt.fileio import read_json

    doc = read_json(path, "run file", error=InvalidParameterError)
    if not isinstance(doc, dict) or "trajectory" not in doc or "obstacles" not in doc:
        raise InvalidParameterError(
            f"{path} is not a run document (expected the JSON of `coverage-opt simulate --json`)"
        )
    return doc


def run(args: argparse.Namespace) -> int:
    from matplotlib.animation import PillowWriter

    from coverage_opt.errors import CoverageOptError, InvalidParameterError
    from coverage_opt.fileio import atomic_output, check_outputs, prepare_output
    from coverage_opt.sim.animate import animate_run
    from coverage_opt.validate import at_most, integer_at_least

    fps = integer_at_least(args.fps, "--fps", 1, text=True)
    at_most(fps, 1000, f"--fps {fps}", limit_name="1000 frames per second")
    frames = integer_at_least(args.frames, "--frames", 2, text=True)
    dpi = integer_at_least(args.dpi, "--dpi", 1, text=True)
    at_most(dpi, MAX_DPI, f"--dpi {dpi}", limit_name=f"MAX_DPI = {MAX_DPI}")
    budget = integer_at_least(args.max_memory, "--max-memory", 1, text=True)
    need = frame_memory(frames, dpi)
    at_most(
        need, budget * 10**6,
        f"{frames} frames at --dpi {dpi} need {need / 1e6:.0f} MB while the GIF is built, which",
        limit_name=f"--max-memory {budget} MB", hint="fewer frames, a lower dpi or --max-memory MB",
    )
    check_outputs({"--out": args.out}, [args.run_file])
    out = prepare_output(args.out, "--out")
    doc = load_run_document(args.run_file)
    with atomic_output(out, "--out") as tmp:
        try:
            fig, anim = animate_run(
                doc, frames=frames, interval_ms=max(1, int(1000 / fps)), figsize=FIGSIZE
            )
            anim.save(str(tmp), writer=PillowWriter(fps=fps), dpi=dpi)
        except CoverageOptError:
            raise
        except (KeyError, TypeError, ValueError, IndexError, AttributeError) as exc:
            # the run document is input: a field of the wrong type or shape is bad input
            raise InvalidParameterError(
                f"{args.run_file} is not a valid run document ({type(exc).__name__}: "
                f"{' '.join(str(exc).split())[:200]})"
            ) from exc
    print(f"wrote {out} ({frames} frames)")
    return 0
