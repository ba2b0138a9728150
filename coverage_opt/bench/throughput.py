"""Throughput suite (issue 18): sweeps on Dask against the local pool; JSON output speed.

Two measurements, each a ratio of timings taken in one run on one machine:

* ``executor``: one sweep of identical runs (kind ``patrol`` on the named ``L-shape`` region
  at ``R_c = 1 m``, with its artifact: ~0.3 s each on an idle core; :data:`SWEEP_RUNS` runs)
  run twice from scratch by :func:`~coverage_opt.experiments.runner.run_experiment` with the
  same number of workers (every usable CPU): the local process pool, then ``executor="dask"``
  with an embedded ``distributed.LocalCluster`` (its start-up and shut-down included). The
  ratio is the throughput of Dask relative to the pool, ``wall(local) / wall(dask)`` (target
  >= 0.8 on 200 runs); the two records files must hold the same records apart from
  ``timings``, ``worker``, ``env`` and the run's own timings inside its result (``elapsed_s``,
  ``*time_s``), and the artifacts must be the same bytes. Short runs are the hard case for a
  remote executor (Dask spends ~10 ms of CPU per run in its scheduler and workers, and ~3
  CPU-seconds starting and stopping the cluster); the closed-loop runs of a real sweep
  (seconds each) amortise both. Skipped when ``distributed`` is not installed.
* ``json``: ``coverage-opt patrol --region SQUARE --radius 1 --json`` on a square needing
  ~10^5 disks, against the library call it wraps (``cover_region`` + ``plan_patrol``), each in
  a fresh interpreter (median of :data:`JSON_REPEATS`):

  - ``command_over_library``: the command's own time (``main([...])`` timed inside the
    process after the stage imports: parser, region loading, cover, patrol, the independent
    ``check_patrol``, the document and the JSON written to a file) over the time the same call
    spent inside ``cover_region`` + ``plan_patrol`` (timed by wrapping the two functions), so
    both come from one run at one load (target <= 1.5);
  - ``process_over_script``: the whole ``coverage-opt`` process (interpreter start, imports,
    the command) over a Python script doing the library call (interpreter, imports, cover,
    patrol), both timed from outside;
  - ``speedup``: the reference encoder (``json.dumps(to_jsonable(doc))``) over
    :func:`coverage_opt.jsonable.dumps` on the same document.

The command runs as a child process (``python -m coverage_opt``), so this suite does not import
the command layer above it.
"""

from __future__ import annotations

import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from coverage_opt.bench.targets import target

__all__ = [
    "REQUIRES",
    "SWEEP_RUNS",
    "JSON_DISKS",
    "run",
    "measure_executors",
    "measure_json",
    "square_wkt",
]

REQUIRES: tuple[str, ...] = (
    "coverage_opt.experiments.runner",
    "coverage_opt.cover.modes",
    "coverage_opt.patrol.path",
)

SWEEP_RUNS: dict[str, int] = {"quick": 200, "full": 200}
"""Runs of the executor sweep per profile."""

JSON_DISKS: dict[str, int] = {"quick": 100_000, "full": 100_000}
"""Disks of the ``patrol --json`` square per profile."""

JSON_REPEATS: dict[str, int] = {"quick": 3, "full": 5}

SWEEP_RADIUS = 1.0
"""R_c of the executor sweep's patrol runs [m]."""

_VOLATILE = ("timings", "worker", "env")
_RUN_TIMINGS = ("elapsed_s", "wall_s", "cpu_s")


def _without_timings(obj: Any) -> Any:
    """``obj`` without the keys that hold measured times (see the module docstring)."""
    if isinstance(obj, dict):
        return {
            k: _without_timings(v)
            for k, v in obj.items()
            if k not in _RUN_TIMINGS and not k.endswith("time_s")
        }
    if isinstance(obj, list):
        return [_without_timings(v) for v in obj]
    return obj


def _sweep_toml(runs: int) -> str:
    return (
        '[experiment]\nname = "throughput"\n'
        "description = \"coverage-opt bench throughput: identical patrol runs\"\n"
        '[[sweep]]\nkind = "patrol"\n'
        f'seeds = {{start = 0, count = {runs}}}\n'
        f'params = {{regions = ["L-shape"], radius = {SWEEP_RADIUS}}}\n'
    )


def _records(path: Path) -> dict[str, dict[str, Any]]:
    from coverage_opt.experiments.records import read_records

    return {
        r["run_id"]: _without_timings({k: v for k, v in r.items() if k not in _VOLATILE})
        for r in read_records(path)
    }


def _artifacts(out: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted((out / "artifacts").glob("*.json"))}


def measure_executors(runs: int, jobs: int | None = None) -> dict[str, Any]:
    """Run one sweep with the local pool and with Dask's ``LocalCluster``; compare them.

    Parameters
    ----------
    runs : int
        Runs in the sweep.
    jobs : int, optional
        Workers of both executors (default: every usable CPU).

    Returns
    -------
    dict
        ``runs``, ``jobs``, ``local_s`` and ``dask_s`` (wall time of ``run_experiment``
        [s]), ``dask_over_local_throughput`` (``local_s / dask_s``), ``same_records`` and
        ``same_artifacts`` (bool), ``failed`` (failures of either executor).
    """
    from coverage_opt.experiments.executors import usable_cpus
    from coverage_opt.experiments.runner import run_experiment

    workers = jobs if jobs is not None else usable_cpus()
    with tempfile.TemporaryDirectory(prefix="coverage-opt-bench-") as tmp:
        base = Path(tmp)
        spec = base / "throughput.toml"
        spec.write_text(_sweep_toml(runs))
        local = run_experiment(spec, base / "local", jobs=workers)
        dask = run_experiment(spec, base / "dask", jobs=workers, executor="dask")
        same_records = _records(local.records) == _records(dask.records)
        same_artifacts = _artifacts(base / "local") == _artifacts(base / "dask")
    return {
        "runs": runs,
        "jobs": workers,
        "local_s": local.wall_s,
        "dask_s": dask.wall_s,
        "dask_over_local_throughput": local.wall_s / dask.wall_s,
        "same_records": bool(same_records and local.completed == dask.completed == runs),
        "same_artifacts": bool(same_artifacts),
        "failed": local.failed + dask.failed,
    }


def square_wkt(disks: int, radius: float = 1.0) -> str:
    """WKT of the axis-aligned square whose area is ``disks`` hexagonal cells of ``radius``."""
    side = math.sqrt(disks * 1.5 * math.sqrt(3.0)) * radius
    return f"POLYGON ((0 0, {side!r} 0, {side!r} {side!r}, 0 {side!r}, 0 0))"


_LIBRARY = """
import json, sys, time
from coverage_opt.cover.modes import cover_region
from coverage_opt.cover.region import load_region
from coverage_opt.patrol.path import plan_patrol
region = load_region(sys.argv[1])
t0 = time.perf_counter()
cover = cover_region(region, 1.0, mode="paper")
path = plan_patrol(cover, None, mode="complete")
t1 = time.perf_counter()
print(json.dumps({"library_s": t1 - t0, "disks": int(cover.centers.shape[0]),
                  "waypoints": int(path.poses.shape[0])}))
"""

_COMMAND = """
import json, sys, time
import coverage_opt.cover.modes as modes
import coverage_opt.patrol.path as path
from coverage_opt.cli import main
spent = []
def timed(fn):
    def call(*args, **kwargs):
        t = time.perf_counter()
        try:
            return fn(*args, **kwargs)
        finally:
            spent.append(time.perf_counter() - t)
    return call
modes.cover_region = timed(modes.cover_region)  # the command imports them at call time
path.plan_patrol = timed(path.plan_patrol)
args = ["patrol", "--region", sys.argv[1], "--radius", "1", "--json"]
real = sys.stdout
with open(sys.argv[2], "w") as sys.stdout:
    t0 = time.perf_counter()
    code = main(args)
    t1 = time.perf_counter()
sys.stdout = real
assert len(spent) == 2, spent
inside = sum(spent)
from coverage_opt.commands.patrol import patrol_document
from coverage_opt.cover.modes import cover_region
from coverage_opt.cover.region import load_region
from coverage_opt.jsonable import dumps, to_jsonable
from coverage_opt.patrol.path import plan_patrol
doc = patrol_document(plan_patrol(cover_region(load_region(sys.argv[1]), 1.0, mode="paper"),
                                  None, mode="complete"))
t2 = time.perf_counter()
reference = json.dumps(to_jsonable(doc), allow_nan=False, separators=(",", ":"))
t3 = time.perf_counter()
fast = dumps(doc)
t4 = time.perf_counter()
same = json.loads(reference) == json.loads(fast)
print(json.dumps({"code": code, "command_s": t1 - t0, "inside_s": inside,
                  "reference_s": t3 - t2,
                  "orjson_s": t4 - t3, "same_values": same, "bytes": len(fast)}))
"""


def _child(code: str, *args: str) -> tuple[float, dict[str, Any]]:
    """Run ``python -c code args``: (wall time from outside [s], its JSON report)."""
    env = dict(os.environ)
    root = str(Path(__file__).resolve().parents[2])
    env["PYTHONPATH"] = root + os.pathsep + env.get("PYTHONPATH", "")
    t0 = time.perf_counter()
    done = subprocess.run(
        [sys.executable, "-c", code, *args], capture_output=True, text=True, env=env,
        timeout=600, check=False,
    )
    wall = time.perf_counter() - t0
    if done.returncode != 0:
        raise RuntimeError(f"bench child failed ({done.returncode}): {done.stderr[-2000:]}")
    return wall, json.loads(done.stdout.strip().splitlines()[-1])


def _process(args: list[str], stdout_path: Path) -> float:
    """Wall time of ``python -m coverage_opt ARGS > stdout_path`` [s]."""
    env = dict(os.environ)
    root = str(Path(__file__).resolve().parents[2])
    env["PYTHONPATH"] = root + os.pathsep + env.get("PYTHONPATH", "")
    with open(stdout_path, "wb") as out:
        t0 = time.perf_counter()
        done = subprocess.run(
            [sys.executable, "-m", "coverage_opt", *args], stdout=out, stderr=subprocess.PIPE,
            env=env, timeout=600, check=False,
        )
        wall = time.perf_counter() - t0
    if done.returncode != 0:
        raise RuntimeError(f"coverage-opt {args[0]} failed: {done.stderr[-2000:]!r}")
    return wall


def measure_json(disks: int, repeats: int) -> dict[str, Any]:
    """Time ``patrol --json`` against the library call (see the module docstring).

    Returns
    -------
    dict
        ``disks``, ``waypoints``, ``bytes``; medians [s] of ``library_s`` (the library call in
        its own script), ``command_s`` (``main()``), ``inside_s`` (the time ``main()`` spent in
        ``cover_region`` + ``plan_patrol``), ``script_process_s``, ``command_process_s``,
        ``reference_s``, ``orjson_s``; the median ratios ``command_over_library``
        (``command_s / inside_s`` of each repeat), ``process_over_script``, ``speedup``;
        ``same_values`` (the reference and the fast encoder give equal documents) and
        ``samples`` (every repeat).
    """
    samples: dict[str, list[float]] = {
        k: []
        for k in ("library_s", "command_s", "inside_s", "command_over_library",
                  "script_process_s", "command_process_s", "reference_s", "orjson_s")
    }
    meta: dict[str, Any] = {}
    same = True
    with tempfile.TemporaryDirectory(prefix="coverage-opt-bench-") as tmp:
        region = Path(tmp) / "square.wkt"
        region.write_text(square_wkt(disks))
        out = Path(tmp) / "out.json"
        for _ in range(repeats):
            wall, lib = _child(_LIBRARY, str(region))
            samples["library_s"].append(lib["library_s"])
            samples["script_process_s"].append(wall)
            meta = {"disks": lib["disks"], "waypoints": lib["waypoints"]}
            samples["command_process_s"].append(
                _process(["patrol", "--region", str(region), "--radius", "1", "--json"], out)
            )
            _, cmd = _child(_COMMAND, str(region), str(out))
            if cmd["code"] != 0:
                raise RuntimeError(f"coverage-opt patrol exited with {cmd['code']}")
            for key in ("command_s", "inside_s", "reference_s", "orjson_s"):
                samples[key].append(cmd[key])
            samples["command_over_library"].append(cmd["command_s"] / cmd["inside_s"])
            same = same and bool(cmd["same_values"])
            meta["bytes"] = cmd["bytes"]
    med = {k: statistics.median(v) for k, v in samples.items()}
    return {
        **meta,
        **med,
        "command_over_library": med["command_over_library"],
        "process_over_script": med["command_process_s"] / med["script_process_s"],
        "speedup": med["reference_s"] / med["orjson_s"],
        "same_values": same,
        "samples": samples,
    }


def run(
    profile: str = "quick", progress: Callable[[str], None] | None = None
) -> dict[str, Any]:
    """Run the suite; see the module docstring."""
    say = progress or (lambda _msg: None)
    results: dict[str, Any] = {}
    ratios: dict[str, float] = {}
    targets: list[dict[str, Any]] = []
    skipped: dict[str, str] = {}

    disks = JSON_DISKS[profile]
    say(f"  throughput: patrol --json on ~{disks} disks ({JSON_REPEATS[profile]} repeats)")
    js = measure_json(disks, JSON_REPEATS[profile])
    results["json"] = js
    ratios["throughput.json.command_over_library"] = js["command_over_library"]
    ratios["throughput.json.speedup"] = js["speedup"]
    targets.append(
        target(f"patrol --json at {js['disks']} disks / cover+patrol", js["command_over_library"],
               "<=", 1.5, "x")
    )

    try:
        import distributed  # noqa: F401
    except ImportError as exc:
        skipped["throughput.executor"] = f"distributed not importable ({exc})"
    else:
        runs = SWEEP_RUNS[profile]
        say(f"  throughput: {runs}-run sweep, local pool then Dask LocalCluster")
        ex = measure_executors(runs)
        results["executor"] = ex
        ratios["throughput.executor.dask_over_local"] = ex["dask_over_local_throughput"]
        targets.append(
            target(f"Dask LocalCluster / local pool throughput, {runs} runs",
                   ex["dask_over_local_throughput"], ">=", 0.8, "x")
        )
        targets.append(
            target("Dask records = local records (apart from timings)",
                   float(ex["same_records"] and ex["same_artifacts"]), ">=", 1.0)
        )
    return {"results": results, "ratios": ratios, "targets": targets, "skipped": skipped}
