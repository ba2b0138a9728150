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
    p.add_argument(
        "--no-progress", action="store_true", help="no progress on stderr (default: shown)"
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
    check_run_document(doc, path)
    return doc


def check_run_document(doc: dict, where: str) -> None:
    """Check the fields of a run document that the animation reads (types, shapes, values).

    A document that passes draws without a data error; one that does not is an
    :class:`~coverage_opt.errors.InvalidParameterError` naming the field.
    """
    import numpy as np

    from coverage_opt.errors import CoverageOptError, InvalidParameterError

    def bad(field: str, expected: str) -> InvalidParameterError:
        return InvalidParameterError(f"{where}: run document field {field} must be {expected}")

    def numbers(value: object, field: str, shape: str = "a list of numbers") -> np.ndarray:
        if not isinstance(value, list) or any(isinstance(v, bool | str | dict) for v in value):
            raise bad(field, shape)
        try:
            arr = np.asarray(value, dtype=float)
        except (TypeError, ValueError) as exc:
            raise bad(field, shape) from exc
        if not np.all(np.isfinite(arr)):
            raise bad(field, shape + " (finite)")
        return arr

    def table(value: object, field: str) -> dict:
        if not isinstance(value, dict):
            raise bad(field, "a JSON object")
        return value

    def number(value: object, field: str, low: float = 0.0) -> float:
        if isinstance(value, bool) or not isinstance(value, int | float) or not value >= low:
            raise bad(field, f"a number >= {low:g}")
        return float(value)

    tr = table(doc["trajectory"], "trajectory")
    cols = {k: numbers(tr.get(k), f"trajectory.{k}") for k in ("t", "x", "y", "theta")}
    sizes = {c.shape for c in cols.values()}
    if len(sizes) != 1 or cols["t"].ndim != 1 or cols["t"].size < 1:
        raise bad("trajectory", "t, x, y, theta lists of one equal length >= 1")
    if np.any(np.diff(cols["t"]) < 0):
        raise bad("trajectory.t", "non-decreasing")
    cov = table(doc.get("coverage"), "coverage")
    if numbers(cov.get("t"), "coverage.t").shape != numbers(
        cov.get("fraction"), "coverage.fraction"
    ).shape:
        raise bad("coverage", "t and fraction lists of equal length")
    number(doc.get("coverage_radius"), "coverage_radius", 1e-300)
    number(table(doc.get("robot"), "robot").get("radius"), "robot.radius")
    if doc.get("sensing_radius") is not None:
        number(doc["sensing_radius"], "sensing_radius", 1e-300)
    if not isinstance(doc.get("name", ""), str):
        raise bad("name", "a string")
    centers = numbers(doc.get("centers"), "centers", "a list of [x, y] pairs")
    if centers.size % 2 or (centers.ndim != 2 and centers.size):
        raise bad("centers", "a list of [x, y] pairs")
    reg = table(doc.get("region"), "region")
    rings = [numbers(reg.get("exterior"), "region.exterior", "a list of [x, y] pairs")]
    holes = reg.get("holes")
    if not isinstance(holes, list):
        raise bad("region.holes", "a list of rings")
    rings += [numbers(h, f"region.holes[{i}]", "a list of [x, y] pairs") for i, h in
              enumerate(holes)]
    for i, ring in enumerate(rings):
        if ring.ndim != 2 or ring.shape[1:] != (2,) or len(ring) < 3:
            raise bad("region" if i == 0 else f"region.holes[{i - 1}]", "at least 3 [x, y] pairs")
    obstacles = doc["obstacles"]
    if not isinstance(obstacles, list):
        raise bad("obstacles", "a list")
    from coverage_opt.trajectory.obstacles import Obstacle

    for i, ob in enumerate(obstacles):
        ob = table(ob, f"obstacles[{i}]")
        try:
            Obstacle(
                tuple(numbers(ob.get("center"), f"obstacles[{i}].center")),
                number(ob.get("radius"), f"obstacles[{i}].radius"),
                tuple(numbers(ob.get("velocity"), f"obstacles[{i}].velocity")),
                tuple(
                    tuple(row) for row in numbers(
                        ob.get("schedule"), f"obstacles[{i}].schedule", "a list of [t, vx, vy]"
                    ).reshape(-1, 3)
                ),
            )
        except CoverageOptError as exc:
            raise InvalidParameterError(f"{where}: run document obstacles[{i}]: {exc}") from exc
        except ValueError as exc:  # reshape of a schedule that is not rows of 3
            raise bad(f"obstacles[{i}].schedule", "a list of [t, vx, vy] rows") from exc


def run(args: argparse.Namespace) -> int:
    from matplotlib.animation import PillowWriter

    from coverage_opt.commands._progress import StepProgress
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
    fig, anim = animate_run(doc, frames=frames, interval_ms=max(1, int(1000 / fps)),
                            figsize=FIGSIZE)
    for ax in fig.axes:  # the map is in metres
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
    bar = StepProgress(frames, f"animate {out.name}", "frames", enabled=not args.no_progress)
    with atomic_output(out, "--out") as tmp:
        anim.save(
            str(tmp),
            writer=PillowWriter(fps=fps),
            dpi=dpi,
            progress_callback=lambda i, n: bar.update(i + 1),
        )
    bar.close(frames)
    print(f"wrote {out} ({frames} frames, {frames / fps:.1f} s at {fps} fps)")
    return 0
