"""The tables of a bench result document, one builder per suite (:data:`BUILDERS`, in report
order), over :class:`Table` (a titled table of strings with plain-text and Markdown forms).
:mod:`coverage_opt.bench.report` turns them into report pages and summaries."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from coverage_opt.experiments.pages import word

__all__ = [
    "Table",
    "BUILDERS",
    "fmt",
    "mib",
    "ms",
    "scaling_tables",
    "hotspot_table",
    "solver_tables",
    "limits_tables",
    "throughput_tables",
    "route_tables",
]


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


def fmt(x: Any, spec: str = ".3g") -> str:
    if x is None:
        return "-"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, int | float):
        return format(x, spec)
    return str(x)


def mib(b: Any) -> str:
    return "-" if b is None else f"{b / 2**20:.1f}"


def ms(x: Any) -> str:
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
                ms(t["rectangle"]["median_s"]),
                ms(t["cover"]["median_s"]),
                ms(t["certificate"]["median_s"]),
                ms(t.get("delaunay", {}).get("median_s")),
                ms(t["patrol"]["median_s"]),
                fmt(r["total_s"], ".3g"),
                fmt(g.get("total"), ".3g"),
                mib(traced.get("cover")),
                mib(traced.get("patrol")),
                mib(r.get("rss_peak_delta_bytes")),
                fmt(r["complete"]),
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
                    fmt(h["tottime_s"], ".3g"),
                    fmt(h["cumtime_s"], ".3g"),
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
        row = [str(c["obstacles"]), str(c["samples"]), ms(c["build_s"].get("median"))]
        for name in names:
            row.append(ms(c["solvers"].get(name, {}).get("replan_s", {}).get("median")))
        for name in names:
            if name != "interval":
                row.append(fmt(c["ratios"].get(f"{name}_over_interval.replan"), ".3g"))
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
    inter = [c for c in results["cells"] if all("interleaved" in v for v in c["solvers"].values())]
    if inter:
        rows = []
        for c in inter:
            per = c["solvers"]
            row = [str(c["obstacles"]), str(c["samples"])]
            row.append(ms(per[names[0]]["interleaved"]["build_s"].get("median")))
            row += [ms(per[n]["interleaved"]["replan_s"].get("median")) for n in names if n in per]
            row += [
                fmt(c["ratios"].get(f"{n}_over_interval.replan_interleaved"), ".3g")
                for n in names
                if n != "interval"
            ]
            rows.append(row)
        tables.append(
            Table(
                "Solvers interleaved: median time per re-plan, every solver in turn per re-plan",
                ["obst.", "samples", "build [ms]"]
                + [f"{n} [ms]" for n in names]
                + [f"{n}/interval" for n in names if n != "interval"],
                rows,
                "the same problems, each built once per re-plan and solved by every solver in "
                "turn (order rotated): every call starts with caches another method filled, as "
                "in a loop with other work between re-plans.",
            )
        )
    tails = []
    for c in results["cells"]:
        per = c["solvers"]
        row = [str(c["obstacles"]), str(c["samples"])]
        row += [ms(per.get(n, {}).get("cold_first_call_s")) for n in names]
        row += [ms(per.get(n, {}).get("replan_s", {}).get("p95")) for n in names]
        row += [
            fmt(c.get("per_replan_ratio_median", {}).get(n), ".3g")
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
                [[n, fmt(est[n], ".3g")] for n in names_est],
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
                    fmt(r.get("planning_time_s"), ".3g"),
                    fmt(r.get("duration_s"), ".4g"),
                    fmt(r.get("real_time_factor"), ".3g"),
                    fmt(r.get("replans")),
                    ms(r.get("replan_time_median_s")),
                    ms(r.get("replan_time_p95_s")),
                    fmt(r.get("fallbacks")),
                    fmt(r.get("collisions")),
                    fmt(r.get("final_coverage"), ".4f"),
                    fmt(dub.get("median"), ".4f"),
                    fmt(dub.get("p95"), ".4f"),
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
                    fmt(r["area_rc2"], "g"),
                    str(r["count"]),
                    fmt(r["ratio_to_kershner"], ".4f"),
                    fmt(r["complete"]),
                    fmt(r["coverage_radius_rc"], ".4f"),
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
                    fmt(r["area_rc2"], "g"),
                    str(r["count"]),
                    fmt(r["ratio"], ".4f"),
                    str(r["jumps"]),
                    fmt(r["paper_visited_fraction"], ".3f"),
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
            rows.append([label, str(s.get("count", 0))] + [fmt(s.get(q), ".4f") for q in qs])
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
                [[fmt(js["inside_s"]), fmt(js["command_s"]),
                  fmt(js["command_over_library"]), fmt(js["library_s"]),
                  fmt(js["script_process_s"]),
                  fmt(js["command_process_s"]), fmt(js["process_over_script"]),
                  fmt(js["reference_s"]), fmt(js["orjson_s"]), fmt(js["speedup"])]],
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
                [[fmt(ex["local_s"]), fmt(ex["dask_s"]),
                  fmt(ex["dask_over_local_throughput"]), fmt(ex["same_records"]),
                  fmt(ex["same_artifacts"]), str(ex["failed"])]],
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
            [[fmt(r["smooth_s"]), fmt(r["smooth_cpu_s"]), fmt(r["paper_s"]),
              str(r["states"]), str(r["vias"]), str(r["infeasible_legs"]), str(r["feasible"])]],
            note="coverage_opt.motion.route.route_states alone (cover and patrol planned once "
            "before); target: smooth under 2 s at 400 waypoints. states: waypoints plus via "
            "poses of repaired legs.",
        )
    ]


BUILDERS: list[tuple[str, Any]] = [
    ("scaling", scaling_tables),
    ("scaling", hotspot_table),
    ("solvers", solver_tables),
    ("limits", limits_tables),
    ("throughput", throughput_tables),
    ("route", route_tables),
]
