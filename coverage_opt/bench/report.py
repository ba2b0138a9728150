"""Tables (and, through :mod:`coverage_opt.plotting.bench`, figures) from a bench result document.

The report of issue 7 calls :func:`bench_tables` / :func:`add_bench_section` with a result JSON
written by ``coverage-opt bench``; nothing here runs a benchmark.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from coverage_opt.experiments.pages import word

__all__ = [
    "Table",
    "load_results",
    "find_results",
    "bench_tables",
    "bench_pages",
    "section_bench",
    "summary_text",
    "markdown_text",
    "machine_text",
    "scaling_tables",
    "solver_tables",
    "limits_tables",
]


def load_results(path: str | Path) -> dict[str, Any]:
    """Read a bench result JSON (see :mod:`coverage_opt.bench.run`)."""
    return json.loads(Path(path).read_text())


def find_results(*dirs: str | Path) -> dict[str, Any] | None:
    """The newest bench result in ``dirs`` (default ``reports/bench``), or None.

    Every ``bench-*.json`` with the result schema is a candidate; the newest by its recorded
    ``machine.timestamp`` (file modification time when absent) is returned, with
    ``source_file`` set to its path and ``source_candidates`` to the number of candidates. After
    ``coverage-opt bench`` has run on this machine its result is the newest, so the report shows
    this machine's numbers instead of the committed reference run.
    """
    from coverage_opt.bench.run import SCHEMA

    found: list[tuple[str, float, Path, dict[str, Any]]] = []
    for d in dirs or ("reports/bench",):
        d = Path(d)
        if not d.is_dir():
            continue
        for path in d.glob("bench-*.json"):
            try:
                doc = load_results(path)
            except (OSError, UnicodeDecodeError, json.JSONDecodeError):
                continue
            if isinstance(doc, dict) and doc.get("schema") == SCHEMA:
                stamp = str((doc.get("machine") or {}).get("timestamp") or "")
                found.append((stamp, path.stat().st_mtime, path, doc))
    if not found:
        return None
    found.sort(key=lambda f: (f[0], f[1]))
    _, _, path, doc = found[-1]
    doc.setdefault("source_file", str(path))
    doc["source_candidates"] = len(found)
    return doc


def _committed(path: Path) -> bool | None:
    """Whether ``path`` is tracked by git and unmodified (``None``: not in a git checkout)."""
    import subprocess

    try:
        tracked = subprocess.run(
            ["git", "-C", str(path.parent), "ls-files", "--error-unmatch", path.name],
            capture_output=True, text=True, timeout=5,
        )
        if tracked.returncode != 0:
            return False if "not a git repository" not in tracked.stderr else None
        diff = subprocess.run(
            ["git", "-C", str(path.parent), "diff", "--quiet", "HEAD", "--", path.name],
            capture_output=True, timeout=5,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    return diff.returncode == 0


def source_line(doc: Mapping[str, Any]) -> str:
    """The bench section's first line: which machine and commit, and whether it is this one.

    Compares the result's CPU model, logical core count and RAM with this machine's; names the
    file and says whether it is the reference run committed with the repository.
    """
    from coverage_opt.bench.machine import cpu_info, memory_total_bytes

    m = doc.get("machine", {})
    cpu = m.get("cpu", {})
    here = cpu_info()
    ram = m.get("memory_total_bytes")
    here_ram = memory_total_bytes()
    same = (
        cpu.get("model") == here.get("model")
        and cpu.get("logical_cores") == here.get("logical_cores")
        and (ram is None or here_ram is None or abs(ram - here_ram) <= 0.02 * max(ram, 1))
    )
    commit = str(m.get("git_commit") or "unknown")
    src = doc.get("source_file")
    committed = _committed(Path(src)) if src else None
    what = (
        "the reference run committed with the repository"
        if committed
        else "a result of coverage-opt bench"
    )
    where = (
        "the same CPU model, core count and RAM as this machine"
        if same
        else "NOT this machine: run `coverage-opt bench` to measure this one"
    )
    return (
        f"Measured on {cpu.get('model') or 'an unknown CPU'} ({cpu.get('logical_cores')} "
        f"logical cores, {'-' if ram is None else f'{ram / 2**30:.0f} GiB'}) at commit "
        f"{commit[:12]}, {m.get('timestamp')} ({doc.get('profile')} profile): {what} "
        f"({src}, newest of {doc.get('source_candidates', 1)} result files), {where}."
    )


class Table:
    """A titled table of strings: ``title``, ``header`` (list), ``rows`` (list of lists)."""

    __slots__ = ("title", "header", "rows", "note")

    def __init__(self, title: str, header: list[str], rows: list[list[str]], note: str = ""):
        self.title, self.header, self.rows, self.note = title, header, rows, note

    def to_text(self) -> str:
        """Fixed-width plain text."""
        cols = [self.header, *self.rows]
        widths = [max(len(str(r[i])) for r in cols) for i in range(len(self.header))]
        line = lambda r: "  ".join(str(c).rjust(w) for c, w in zip(r, widths, strict=True))  # noqa: E731
        out = [self.title, line(self.header), "  ".join("-" * w for w in widths)]
        out += [line(r) for r in self.rows]
        if self.note:
            out.append(self.note)
        return "\n".join(out)

    def to_markdown(self) -> str:
        """GitHub-flavoured Markdown."""
        out = [f"**{self.title}**", "", "| " + " | ".join(self.header) + " |"]
        out.append("|" + "---|" * len(self.header))
        out += ["| " + " | ".join(str(c) for c in r) + " |" for r in self.rows]
        if self.note:
            out += ["", self.note]
        return "\n".join(out)


def _fmt(x: Any, spec: str = ".3g") -> str:
    if x is None:
        return "-"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, int | float):
        return format(x, spec)
    return str(x)


def _mib(b: Any) -> str:
    return "-" if b is None else f"{b / 2**20:.1f}"


def machine_text(machine: Mapping[str, Any]) -> str:
    """One paragraph describing the machine of a result document."""
    cpu = machine.get("cpu", {})
    pk = machine.get("packages", {})
    ram = machine.get("memory_total_bytes")
    threads = {k: v for k, v in machine.get("thread_env", {}).items() if v is not None}
    blas = machine.get("blas", {}).get("blas", {})
    return (
        f"{cpu.get('model')} ({cpu.get('mhz')} MHz), {cpu.get('usable_cores')} usable of "
        f"{cpu.get('logical_cores')} logical cores, "
        f"{'-' if ram is None else f'{ram / 2**30:.1f} GiB'} RAM; {machine.get('platform')}; "
        f"Python {machine.get('python')}; "
        + ", ".join(f"{k} {v}" for k, v in pk.items() if v is not None)
        + f"; BLAS {blas.get('name', '?')} {blas.get('version', '')}; thread env "
        + (", ".join(f"{k}={v}" for k, v in threads.items()) or "unset")
        + f"; load average {machine.get('load_average')}"
        + f"; commit {machine.get('git_commit')}; {machine.get('timestamp')}"
    )


def bench_tables(doc: Mapping[str, Any]) -> list[Table]:
    """Every table of a result document, in report order (suites that did not run are absent)."""
    tables: list[Table] = []
    suites = doc.get("suites", {})
    for name, builder in _BUILDERS:
        if name in suites:
            tables.extend(builder(suites[name]["results"]))
    targets = doc.get("targets", [])
    if targets:
        tables.append(
            Table(
                "Targets",
                ["target", "value", "bound", "met"],
                [
                    [t["name"], _fmt(t["value"]), f"{t['op']} {_fmt(t['bound'])}", _fmt(t["met"])]
                    for t in targets
                ],
            )
        )
    if doc.get("skipped"):
        tables.append(
            Table("Skipped", ["part", "reason"], [[k, v] for k, v in doc["skipped"].items()])
        )
    return tables


def markdown_text(doc: Mapping[str, Any]) -> str:
    """The machine paragraph and every table in Markdown (for ``docs/benchmarks.md``)."""
    parts = [f"Machine ({doc.get('profile')} profile): " + machine_text(doc.get("machine", {}))]
    parts += [t.to_markdown() for t in bench_tables(doc)]
    return "\n\n".join(parts)


def summary_text(doc: Mapping[str, Any]) -> str:
    """Plain-text summary of a result document: machine, every table."""
    parts = [f"bench ({doc.get('profile')} profile) on " + machine_text(doc.get("machine", {}))]
    parts += [t.to_text() for t in bench_tables(doc)]
    return "\n\n".join(parts)


def _ms(x: Any) -> str:
    return "-" if x is None else f"{1e3 * x:.3g}"


def scaling_tables(results: Mapping[str, Any]) -> list[Table]:
    """Time and memory per decade, and the growth per decade."""
    if not results.get("decades"):
        return []
    growth = {g["decade"]: g for g in results.get("growth", [])}
    rows = []
    for r in results["decades"]:
        t = r["timing"]
        g = growth.get(r["target_disks"], {})
        traced = r.get("traced_peak_bytes", {})
        rows.append(
            [
                f"{r['target_disks']:.0e}",
                str(r["disks"]),
                _ms(t["rectangle"]["median_s"]),
                _ms(t["cover"]["median_s"]),
                _ms(t["certificate"]["median_s"]),
                _ms(t.get("delaunay", {}).get("median_s")),
                _ms(t["patrol"]["median_s"]),
                _fmt(r["total_s"], ".3g"),
                _fmt(g.get("total"), ".3g"),
                _mib(traced.get("cover")),
                _mib(traced.get("patrol")),
                _mib(r.get("rss_peak_delta_bytes")),
                _fmt(r["complete"]),
            ]
        )
    return [
        Table(
            "Scaling: rectangle + paper cover + certificate, and the complete patrol",
            [
                "decade",
                "N",
                "rect [ms]",
                "cover [ms]",
                "(cert) [ms]",
                "(Qhull) [ms]",
                "patrol [ms]",
                "cover+patrol [s]",
                "growth/decade",
                "cover heap [MiB]",
                "patrol heap [MiB]",
                "RSS peak [MiB]",
                "complete",
            ],
            rows,
            "cover = cover_region('paper'): rectangle, pattern, Step 4 and the exact certificate "
            "(cert = certify alone, part of cover; Qhull = its Delaunay triangulation). "
            "Medians of repeats in a fresh process per decade. heap = tracemalloc peak "
            "(Python + numpy); RSS = ru_maxrss above the resident size before the decade "
            "(all allocations). growth = (t2/t1)^(1/log10(N2/N1)).",
        )
    ]


def hotspot_table(results: Mapping[str, Any], limit: int = 10) -> list[Table]:
    """cProfile's functions with the largest own time at the largest profiled decade."""
    rows = [r for r in results.get("decades", []) if r.get("hotspots")]
    if not rows:
        return []
    r = rows[-1]
    return [
        Table(
            f"Hot spots of cover + patrol at N = {r['disks']} (cProfile, own time)",
            ["function", "where", "calls", "own [s]", "cumulative [s]"],
            [
                [
                    h["function"][:40],
                    h["where"].rsplit("/coverage_opt/", 1)[-1][:48],
                    str(h["calls"]),
                    _fmt(h["tottime_s"], ".3g"),
                    _fmt(h["cumtime_s"], ".3g"),
                ]
                for h in r["hotspots"][:limit]
            ],
            "Compiled code is booked to its Python caller: certificate._build's own time is "
            "mostly the Qhull triangulation (timed alone in the scaling table).",
        )
    ]


def solver_tables(results: Mapping[str, Any]) -> list[Table]:
    """Per-re-plan medians and the ratios to interval, per (obstacles, samples) cell."""
    if not results.get("cells"):
        return []
    names = list(results["solvers"])
    rows = []
    for c in results["cells"]:
        row = [str(c["obstacles"]), str(c["samples"]), _ms(c["build_s"].get("median"))]
        for name in names:
            row.append(_ms(c["solvers"].get(name, {}).get("replan_s", {}).get("median")))
        for name in names:
            if name != "interval":
                row.append(_fmt(c["ratios"].get(f"{name}_over_interval.replan"), ".3g"))
        for name in names:
            st = c["solvers"].get(name, {}).get("statuses", {})
            row.append(", ".join(f"{v} {word(k)}" for k, v in sorted(st.items())))
        rows.append(row)
    header = ["obst.", "samples", "build [ms]"]
    header += [f"{n} [ms]" for n in names]
    header += [f"{n}/interval" for n in names if n != "interval"]
    header += [f"{n} status" for n in names]
    tables = [
        Table(
            "Solvers: median time per re-plan (build_problem + solve), same problems",
            header,
            rows,
            "ratios are of medians over the cell's re-plans (build + solve); ipopt warm-started "
            "with its NLP built once per shape, socp re-solved through cvxpy DPP.",
        )
    ]
    tails = []
    for c in results["cells"]:
        per = c["solvers"]
        row = [str(c["obstacles"]), str(c["samples"])]
        row += [_ms(per.get(n, {}).get("cold_first_call_s")) for n in names]
        row += [_ms(per.get(n, {}).get("replan_s", {}).get("p95")) for n in names]
        row += [
            _fmt(c.get("per_replan_ratio_median", {}).get(n), ".3g")
            for n in names
            if n != "interval"
        ]
        tails.append(row)
    tables.append(
        Table(
            "Solvers: cold first call, 95th percentile per re-plan, median per-re-plan ratio",
            ["obst.", "samples"]
            + [f"{n} cold [ms]" for n in names]
            + [f"{n} p95 [ms]" for n in names]
            + [f"{n}/interval per re-plan" for n in names if n != "interval"],
            tails,
            "cold: the first solve of the cell's shape (ipopt builds its NLP, socp canonicalises "
            "its DPP problem; interval's first call), excluded from the per-re-plan times; the "
            "last columns are medians over re-plans of each re-plan's own time ratio.",
        )
    )
    est = results.get("realtime_factor_estimate") or {}
    names_est = [n for n in names if n in est]
    if names_est:
        tables.append(
            Table(
                f"Planning time per simulated time, estimated: median re-plan time "
                f"({est['cell'][0]} obstacles x {est['cell'][1]} samples) / Ts = {est['ts_s']} s",
                ["solver", "real-time factor (estimate)"],
                [[n, _fmt(est[n], ".3g")] for n in names_est],
                "One re-plan per sampling period; below 1 the planner keeps up with the robot.",
            )
        )
    patrol = results.get("patrol")
    if patrol and patrol.get("runs"):
        rows = []
        for name, r in patrol["runs"].items():
            dub = (r.get("dubins_summary") or {}).get("dubins", {})
            rows.append(
                [
                    name,
                    _fmt(r.get("planning_time_s"), ".3g"),
                    _fmt(r.get("duration_s"), ".4g"),
                    _fmt(r.get("real_time_factor"), ".3g"),
                    _fmt(r.get("replans")),
                    _ms(r.get("replan_time_median_s")),
                    _ms(r.get("replan_time_p95_s")),
                    _fmt(r.get("fallbacks")),
                    _fmt(r.get("collisions")),
                    _fmt(r.get("final_coverage"), ".4f"),
                    _fmt(dub.get("median"), ".4f"),
                    _fmt(dub.get("p95"), ".4f"),
                ]
            )
        tables.append(
            Table(
                f"Whole patrol ({patrol['scenario']}, seed {patrol['seed']}): planning time "
                "against simulated time",
                [
                    "solver",
                    "planning [s]",
                    "simulated [s]",
                    "real-time factor",
                    "re-plans",
                    "median [ms]",
                    "p95 [ms]",
                    "fallbacks",
                    "collisions",
                    "coverage",
                    "leg/Dubins med",
                    "leg/Dubins p95",
                ],
                rows,
                "real-time factor = total planning time (build + solve of every re-plan) / "
                "simulated duration; leg/Dubins: executed rear-axle length of each forward leg "
                "over the Dubins distance between its rear-axle end poses.",
            )
        )
    return tables


def limits_tables(results: Mapping[str, Any]) -> list[Table]:
    """Kershner density ratios, patrol length ratios and the Dubins ratio distribution."""
    if "kershner" not in results or "patrol" not in results:
        return []
    tables = [
        Table(
            "Disk count against Kershner's limit: N pi R_c^2 / area / 1.2092",
            ["mode", "region", "area/R_c^2", "N", "ratio", "complete", "R_cov/R_c"],
            [
                [
                    r["mode"],
                    r["region"],
                    _fmt(r["area_rc2"], "g"),
                    str(r["count"]),
                    _fmt(r["ratio_to_kershner"], ".4f"),
                    _fmt(r["complete"]),
                    _fmt(r["coverage_radius_rc"], ".4f"),
                ]
                for r in results["kershner"]
            ],
            "ratio < 1 only for incomplete covers (complete = no): the paper mode's Step 4 "
            "drops centres outside the region and may leave its boundary uncovered.",
        ),
        Table(
            "Complete patrol length against (N - 1) sqrt(3) R_c",
            ["region", "area/R_c^2", "N", "length/bound", "jumps", "paper visited"],
            [
                [
                    r["region"],
                    _fmt(r["area_rc2"], "g"),
                    str(r["count"]),
                    _fmt(r["ratio"], ".4f"),
                    str(r["jumps"]),
                    _fmt(r["paper_visited_fraction"], ".3f"),
                ]
                for r in results["patrol"]
            ],
        ),
    ]
    for dub in results.get("dubins_runs") or ([results["dubins"]] if results.get("dubins") else []):
        qs = ("min", "p05", "p25", "median", "p75", "p95", "max")
        rows = []
        for key, label in (
            ("dubins", "/ Dubins (drivable legs)"),
            ("reeds_shepp", "/ Reeds-Shepp (drivable legs)"),
            ("dubins_all_legs", "/ Dubins (all legs)"),
            ("reeds_shepp_all_legs", "/ Reeds-Shepp (all legs)"),
            ("max_steer_ratio", "max |phi| / phi_max (all legs)"),
        ):
            if key not in dub["summary"]:
                continue
            s = dub["summary"][key]
            rows.append([label, str(s.get("count", 0))] + [_fmt(s.get(q), ".4f") for q in qs])
        veh = dub["vehicle"]
        tables.append(
            Table(
                f"Executed rear-axle leg length against the shortest car path (OMPL), "
                f"R_c = {dub['radius']:g} m",
                ["ratio", "legs", *qs],
                rows,
                f"{dub['forward_legs']} forward legs of a complete patrol ({dub['region']}, "
                f"R_c = {dub['radius']} m), l = {veh['wheelbase']} m, phi_max = "
                f"{veh['max_steer']} rad, r = l/tan(phi_max) = {veh['min_turning_radius']:.4f} m; "
                f"alpha from {', '.join(dub['alpha_from'])}; "
                f"{dub.get('solver_infeasible_legs', 0)} legs have no steering-feasible a6; "
                f"{dub['legs_over_steer_limit']} legs exceed phi_max (not drivable), "
                f"{dub['legs_below_dubins']} are shorter than Dubins, "
                f"{dub['reverse_legs_skipped']} reverse legs and "
                f"{len(dub['planning_failures'])} planning failures left out.",
            )
        )
    return tables


def throughput_tables(results: Mapping[str, Any]) -> list[Table]:
    """``patrol --json`` against the library call; the Dask sweep against the local pool."""
    tables = []
    js = results.get("json")
    if js:
        tables.append(
            Table(
                f"patrol --json on {js['disks']} disks ({js['waypoints']} waypoints, "
                f"{js['bytes'] / 1e6:.1f} MB): medians [s]",
                ["cover+patrol in the command", "command", "command/library",
                 "cover+patrol script", "script process", "command process", "process ratio",
                 "json reference", "orjson", "speedup"],
                [[_fmt(js["inside_s"]), _fmt(js["command_s"]),
                  _fmt(js["command_over_library"]), _fmt(js["library_s"]),
                  _fmt(js["script_process_s"]),
                  _fmt(js["command_process_s"]), _fmt(js["process_over_script"]),
                  _fmt(js["reference_s"]), _fmt(js["orjson_s"]), _fmt(js["speedup"])]],
                note="command: main() inside its process after the stage imports (parser, "
                "load, cover, patrol, check_patrol, document, JSON to a file), over its own time "
                "in cover_region + plan_patrol; script: the library call alone in a Python "
                "script; process: interpreter, imports and all, timed from outside; reference: "
                "json.dumps(to_jsonable(doc)).",
            )
        )
    ex = results.get("executor")
    if ex:
        tables.append(
            Table(
                f"Sweep of {ex['runs']} patrol runs, {ex['jobs']} workers: wall [s]",
                ["local pool", "Dask LocalCluster", "throughput dask/local", "same records",
                 "same artifacts", "failed"],
                [[_fmt(ex["local_s"]), _fmt(ex["dask_s"]),
                  _fmt(ex["dask_over_local_throughput"]), _fmt(ex["same_records"]),
                  _fmt(ex["same_artifacts"]), str(ex["failed"])]],
                note="Dask's time includes starting the LocalCluster; records compared "
                "without timings, worker and env.",
            )
        )
    return tables


def route_tables(results: Mapping[str, Any]) -> list[Table]:
    """The route's waypoint states of a long patrol: smooth (searched) against paper (checked)."""
    r = results.get("route")
    if not r:
        return []
    return [
        Table(
            f"Route waypoint states of a {r['waypoints']}-waypoint patrol: medians [s]",
            ["smooth (wall)", "smooth (CPU)", "paper (wall)", "states", "vias",
             "infeasible legs", "feasible"],
            [[_fmt(r["smooth_s"]), _fmt(r["smooth_cpu_s"]), _fmt(r["paper_s"]),
              str(r["states"]), str(r["vias"]), str(r["infeasible_legs"]), str(r["feasible"])]],
            note="coverage_opt.motion.route.route_states alone (cover and patrol planned once "
            "before); target: smooth under 2 s at 400 waypoints. states: waypoints plus via "
            "poses of repaired legs.",
        )
    ]


_BUILDERS: list[tuple[str, Any]] = [
    ("scaling", scaling_tables),
    ("scaling", hotspot_table),
    ("solvers", solver_tables),
    ("limits", limits_tables),
    ("throughput", throughput_tables),
    ("route", route_tables),
]


def section_bench(ctx: Any) -> list[Any] | None:
    """Report section builder (issue 7's ``SectionBuilder`` signature): the benchmark pages.

    Looks for a result document (:func:`find_results`) in ``<base_dir>/bench`` and
    ``<base_dir>/../bench`` (the records' folder, e.g. ``reports/<experiment>/``, and its
    parent: ``coverage-opt bench`` writes ``reports/bench/`` by default); returns ``None`` when
    there is none (the section is then omitted). Register it in
    ``coverage_opt.experiments.sections.STAGE_SECTIONS`` as
    ``("bench", "Benchmarks: scaling, solver ratios, limits", section_bench)``.
    """
    base = Path(getattr(ctx, "base_dir", "."))
    doc = find_results(base / "bench", base.parent / "bench")
    return None if doc is None else bench_pages(doc)


def _numeric(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _page_table(t: Table) -> Any:
    """A :class:`Table` as a report table (first column repeated in column groups)."""
    from coverage_opt.experiments.pages import Column
    from coverage_opt.experiments.pages import Table as PageTable

    columns = []
    for k, h in enumerate(t.header):
        cells = [str(r[k]) for r in t.rows]
        numeric = bool(cells) and all(_numeric(c) or c == "-" for c in cells)
        columns.append(
            Column(
                h.replace(" [", "\n[", 1) if len(h) > 12 else h,
                key=k == 0,
                align="right" if numeric and k > 0 else "left",
                wrap=48,
            )
        )
    return PageTable(columns, t.rows, heading=t.title, notes=[t.note] if t.note else ())


def _figures_caption(suites: Mapping[str, Any]) -> str:
    """What the figure page shows, from the numbers."""
    parts = []
    growth = [g.get("total") for g in suites.get("scaling", {}).get("results", {}).get(
        "growth", []) if g.get("total") is not None]
    if growth:
        parts.append(
            f"cover + patrol time grows by {min(growth):.3g}-{max(growth):.3g} x per decade of "
            "disks (10 x = linear, dotted)"
        )
    cells = suites.get("solvers", {}).get("results", {}).get("cells", [])
    for other in ("ipopt", "socp"):
        vals = [c["ratios"].get(f"{other}_over_interval.replan") for c in cells]
        vals = [v for v in vals if v is not None]
        if vals:
            parts.append(f"{other} takes {min(vals):.3g}-{max(vals):.3g} x interval's time "
                         "per re-plan")
    dub = suites.get("limits", {}).get("results", {}).get("dubins")
    if dub:
        med = (dub.get("summary", {}).get("dubins") or {}).get("median")
        if med is not None:
            parts.append(f"the median executed leg is {med:.3g} x its shortest Dubins path")
    if not parts:
        return "Benchmark figures."
    text = "; ".join(parts) + "."
    return text[0].upper() + text[1:]


def _kershner_caption(rows: Sequence[Mapping[str, Any]]) -> str:
    complete = [r["ratio_to_kershner"] for r in rows if r["complete"]]
    incomplete = [r["ratio_to_kershner"] for r in rows if not r["complete"]]
    text = (
        f"Complete covers (filled markers, {len(complete)}) lie at "
        f"{min(complete):.3f}-{max(complete):.3f} x Kershner's density (1, dotted)"
        if complete
        else "No complete cover"
    )
    if incomplete:
        below = sum(1 for v in incomplete if v < 1.0)
        text += (f"; {below} of the {len(incomplete)} incomplete covers (hollow) fall below it, "
                 "which only an incomplete cover can")
    return text + "."


def bench_pages(doc: Mapping[str, Any]) -> list[Any]:
    """Report pages (matplotlib Figures, A4 landscape) of a result document: tables, figures.

    The first line (the subtitle) says which machine and commit the numbers come from
    (:func:`source_line`). For the PDF report: ``for fig in bench_pages(load_results(path)):
    pdf.savefig(fig)``.
    """
    import matplotlib.ticker as mticker

    from coverage_opt.experiments.pages import Paragraph, figure_page, flow_pages
    from coverage_opt.plotting import bench as pb

    suites = doc.get("suites", {})
    first = source_line(doc)
    items: list[Any] = [
        Paragraph("Machine: " + machine_text(doc.get("machine", {})), fontsize=8, color="0.3")
    ]
    items += [_page_table(t) for t in bench_tables(doc)]
    pages = flow_pages("Benchmarks: scaling, solver ratios, distance to the limits", items,
                       subtitle=first)
    panels: list[tuple[str, Any]] = []
    if "scaling" in suites:
        res = suites["scaling"]["results"]
        panels.append(("time per stage against the number of disks",
                       lambda ax, r=res: pb.draw_scaling(ax, r, "time")))
        panels.append(("peak memory against the number of disks",
                       lambda ax, r=res: pb.draw_scaling(ax, r, "memory")))
    if "solvers" in suites and suites["solvers"]["results"].get("cells"):
        res = suites["solvers"]["results"]
        panels.append(("ipopt and socp time per re-plan over interval's",
                       lambda ax, r=res: pb.draw_speedups(ax, r)))
    if "limits" in suites:
        res = suites["limits"]["results"]
        if res.get("dubins"):
            panels.append(("executed leg length over the shortest car path",
                           lambda ax, r=res: pb.draw_dubins(ax, r)))
    if panels:
        fig = figure_page("Benchmarks: figures", _figures_caption(suites), first)
        n = len(panels)
        axes = fig.subplots(2 if n > 2 else 1, 2 if n > 1 else 1, squeeze=False).ravel()
        for ax, (title, draw) in zip(axes, panels, strict=False):
            draw(ax)
            ax.set_title(title, fontsize=9)
            for axis in (ax.xaxis, ax.yaxis):
                if axis.get_scale() == "log":
                    axis.set_minor_formatter(mticker.NullFormatter())
        for ax in axes[len(panels):]:
            ax.set_visible(False)
        pages.append(fig)
    if "limits" in suites and suites["limits"]["results"].get("kershner"):
        fig = figure_page(
            "Benchmarks: disk count against Kershner's limit",
            _kershner_caption(suites["limits"]["results"]["kershner"]),
            first,
        )
        ax = fig.subplots()
        pb.draw_kershner(ax, suites["limits"]["results"])
        ax.set_title("N pi R_c^2 / area / 1.2092 against region size, per mode and region",
                     fontsize=9)
        ax.xaxis.set_minor_formatter(mticker.NullFormatter())
        pages.append(fig)
    return pages
