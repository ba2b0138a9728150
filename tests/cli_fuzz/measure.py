"""Run every fuzz case as a real process and report outcomes, peak memory and time.

Not a test (about 2-4 s per case): the numbers of the issue-16 closing note. ::

    python -m tests.cli_fuzz.measure                 # this checkout
    python -m tests.cli_fuzz.measure --tree ../main  # another checkout's code, same cases

Each case runs in its own process group with a time limit (``--timeout``, a hang) and an
address-space cap (``--memory``, a MemoryError instead of swapping the machine); its peak
resident memory comes from ``wait4``. Outcomes: *clean error* (exit status 2 and one line on
stderr), *accepted* (exit status 0 or 1 without a traceback), *other* (a traceback, a hang, a
killed process, any other status) -- and, whatever the status, *destroyed* when a fixture (input)
file changed.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shlex
import signal
import subprocess
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

from tests.cli_fuzz.cases import CASES
from tests.cli_fuzz.fixtures import build, snapshot
from tests.cli_fuzz.test_cli_fuzz import argv_of


def _run(argv: list[str], cwd: Path, tree: Path, timeout: float, memory: int):
    """Run one case; return (status, stderr, wall time [s], hung, peak RSS [KiB])."""
    import threading

    env = dict(os.environ, PYTHONPATH=f"{tree}{os.pathsep}{Path(__file__).parents[2]}")

    def limits() -> None:
        resource.setrlimit(resource.RLIMIT_AS, (memory, memory))

    err_path = cwd.parent / "stderr.txt"
    with open(err_path, "wb") as err_fh:
        t0 = time.perf_counter()
        proc = subprocess.Popen(
            [sys.executable, "-m", "coverage_opt", *argv], cwd=cwd, env=env,
            stdout=subprocess.DEVNULL, stderr=err_fh, start_new_session=True,
            preexec_fn=limits,
        )
        hung = threading.Event()

        def kill() -> None:
            hung.set()
            os.killpg(proc.pid, signal.SIGKILL)

        timer = threading.Timer(timeout, kill)
        timer.start()
        _, wstatus, usage = os.wait4(proc.pid, 0)  # the child's own peak RSS
        timer.cancel()
        wall = time.perf_counter() - t0
        proc.returncode = os.waitstatus_to_exitcode(wstatus)
    err = err_path.read_text("utf-8", "replace")
    return proc.returncode, err, wall, hung.is_set(), usage.ru_maxrss


def classify(code: int | None, err: str, hung: bool) -> str:
    lines = [ln for ln in err.splitlines() if ln.strip()]
    if hung:
        return "other: hang"
    if "Traceback" in err or "internal error" in err:
        return "other: traceback" + (" (MemoryError)" if "MemoryError" in err else "")
    if code == 2 and len(lines) == 1 and ": error: " in lines[0]:
        return "clean error"
    if code in (0, 1):
        return "accepted"
    return f"other: status {code}"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tree", type=Path, default=Path(__file__).resolve().parents[2])
    ap.add_argument("--timeout", type=float, default=60.0)
    ap.add_argument("--memory", type=float, default=4e9, help="address-space cap [bytes]")
    ap.add_argument("--only", nargs="*", help="case ids")
    ap.add_argument("--json", type=Path, help="write every case's numbers here")
    args = ap.parse_args()
    cases = [c for c in CASES if not args.only or c.id in args.only]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        fx = build(Path(tmp) / "fixtures")
        for case in cases:
            work = Path(tempfile.mkdtemp(dir=tmp))
            out, cwd = work / "out", work / "cwd"
            cwd.mkdir()
            if case.setup is not None:
                case.setup(out, fx)
            kept = {k: (out / k).read_bytes() for k in case.keep}
            before = snapshot(fx.root)
            code, err, wall, hung, peak_kb = _run(argv_of(case, fx, out, cwd), cwd, args.tree,
                                                  args.timeout, int(args.memory))
            outcome = classify(code, err, hung)
            destroyed = snapshot(fx.root) != before or any(
                not (out / k).exists() or (out / k).read_bytes() != v for k, v in kept.items()
            )
            if destroyed:
                fx = build(Path(tempfile.mkdtemp(dir=tmp)) / "fixtures")  # fresh inputs
            rows.append({
                "id": case.id, "command": case.command, "expected": case.expect,
                "outcome": outcome, "destroyed": destroyed, "status": code, "wall_s": wall,
                "peak_rss_kb": peak_kb,
                "last_line": (err.strip().splitlines() or [""])[-1][:200],
            })
            print(f"{outcome:32s} {'DESTROYED ' if destroyed else ''}{wall:6.1f} s "
                  f"{peak_kb / 1024:7.0f} MiB  {case.id}", flush=True)
    counts = Counter(r["outcome"] for r in rows)
    print("\noutcomes:", dict(counts), " destroyed:", sum(r["destroyed"] for r in rows))
    wrong = [r["id"] for r in rows if (r["outcome"] == "clean error") != (r["expected"] == "error")
             or r["destroyed"]]
    print("not as expected:", wrong)
    slowest = max(rows, key=lambda r: r["wall_s"])
    print(f"slowest: {slowest['id']} {slowest['wall_s']:.1f} s")
    top = max(rows, key=lambda r: r["peak_rss_kb"])
    print(f"largest peak RSS: {top['id']} {top['peak_rss_kb'] / 1024:.0f} MiB "
          f"({top['wall_s']:.1f} s)")
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1))
    print("cases:", len(rows), shlex.join(["--tree", str(args.tree)]))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
