"""The CLI fuzz cases: every subcommand, bad and edge inputs, each with its expected outcome.

A case is a command line (``{name}`` fields are fixture files of :mod:`.fixtures`, ``{out}`` the
case's own output folder, ``{long}`` a 300-character file name, ``{cwd}`` the folder the case runs
in) and the outcome it must have:

- ``"error"``: exit status 2, exactly one line on stderr, ``coverage-opt CMD: error: ...``,
  matching ``match`` (a regular expression), nothing on stdout;
- ``"ok"``: exit status 0, no error line (``match`` is searched in stdout).

In both cases no file outside ``{out}`` may change (the fixture folder is hashed before and
after), the files named in ``keep`` (inside ``{out}``, made by ``setup``) must be unchanged, and
an accepted case must have written the files named in ``creates``.
"""

from __future__ import annotations

import os
import shutil
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from tests.cli_fuzz.fixtures import Fixtures


@dataclass(frozen=True)
class Case:
    id: str
    argv: str
    expect: str  # "error" | "ok"
    match: str = ""
    setup: Callable[[Path, Fixtures], None] | None = None
    keep: tuple[str, ...] = ()
    creates: tuple[str, ...] = ()  # files (inside {out}) an accepted case must have written

    @property
    def command(self) -> str:
        return self.argv.split()[0] if self.argv else ""


def _write(rel: str, content: bytes | str) -> Callable[[Path, Fixtures], None]:
    def setup(out: Path, fx: Fixtures) -> None:
        path = out / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        if isinstance(content, bytes):
            path.write_bytes(content)
        else:
            path.write_text(content)

    return setup


def _copy(src_key: str, rel: str) -> Callable[[Path, Fixtures], None]:
    def setup(out: Path, fx: Fixtures) -> None:
        path = out / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(getattr(fx, src_key), path)

    return setup


def _link(src_key: str, rel: str) -> Callable[[Path, Fixtures], None]:
    def setup(out: Path, fx: Fixtures) -> None:
        path = out / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        os.symlink(getattr(fx, src_key), path)

    return setup


def _mkdir(rel: str) -> Callable[[Path, Fixtures], None]:
    def setup(out: Path, fx: Fixtures) -> None:
        (out / rel).mkdir(parents=True, exist_ok=True)

    return setup


def _file(rel: str) -> Callable[[Path, Fixtures], None]:
    return _write(rel, "a plain file\n")


E, OK = "error", "ok"

CASES: list[Case] = [
    # ------------------------------------------------------------------ top level
    Case("no-command", "", E, r"required: COMMAND"),
    Case("unknown-command", "bogus", E, r"invalid choice: 'bogus'"),
    Case("version", "--version", OK, r"coverage-opt \d"),
    Case("help", "cover --help", OK, r"usage: coverage-opt cover"),
    # ------------------------------------------------------------------ cover
    Case("cover-rect", "cover --rect 10 10 --radius 1", OK, r"complete"),
    Case("cover-rect-json", "cover --rect 10 6 --radius 1 --json", OK, r'"count"'),
    Case("cover-geojson-certified", "cover --region {sq_geojson} --radius 1 --mode certified",
         OK, r"complete"),
    Case("cover-wkt", "cover --region {sq_wkt} --radius 1", OK, r"disks"),
    Case("cover-toml", "cover --region {sq_toml} --radius 1", OK, r"disks"),
    Case("cover-multi-each", "cover --region {multi} --radius 1 --parts each", OK, r"part 2"),
    Case("cover-circle-15k-vertices", "cover --region {circle15k} --radius 20", OK, r"disks"),
    Case("cover-radius-1e-300", "cover --rect 1 1 --radius 1e-300", E, r"max_points"),
    Case("cover-rect-1e30", "cover --rect 1e30 1e30 --radius 1", E, r"max_points"),
    Case("cover-rect-1e300", "cover --rect 1e300 1e300 --radius 1e-300", E, r"overflow"),
    Case("cover-radius-1e300", "cover --rect 1 1 --radius 1e300", E, r"MAX_COORDINATE"),
    Case("cover-grid-1e4-x-1e4", "cover --rect 10000 10000 --radius 1", E, r"max_points"),
    Case("cover-radius-0", "cover --rect 1 1 --radius 0", E, r"--radius must be finite and > 0"),
    Case("cover-radius-neg", "cover --rect 1 1 --radius -1", E, r"--radius"),
    Case("cover-radius-nan", "cover --rect 1 1 --radius nan", E, r"--radius"),
    Case("cover-radius-inf", "cover --rect 1 1 --radius inf", E, r"--radius"),
    Case("cover-radius-text", "cover --rect 1 1 --radius abc", E, r"must be a number"),
    Case("cover-rect-zero", "cover --rect 0 1 --radius 1", E, r"--rect XW"),
    Case("cover-rect-inf", "cover --rect inf 1 --radius 1", E, r"--rect XW"),
    Case("cover-no-radius", "cover --rect 1 1", E, r"required: --radius"),
    Case("cover-both-sources", "cover --rect 1 1 --region {sq_wkt} --radius 1", E,
         r"not allowed with"),
    Case("cover-region-missing", "cover --region {cwd}/no-such.geojson --radius 1", E,
         r"not found"),
    Case("cover-region-dir", "cover --region {adir}.geojson --radius 1", E, r"not found"),
    Case("cover-region-is-dir", "cover --region {cwd} --radius 1", E, r"unknown region file type"),
    Case("cover-region-badutf8", "cover --region {region_badutf8} --radius 1", E, r"not UTF-8"),
    Case("cover-region-deep", "cover --region {region_deep} --radius 1", E, r"nested too deeply"),
    Case("cover-region-long-name", "cover --region {long}.geojson --radius 1", E,
         r"file name too long"),
    Case("cover-region-empty", "cover --region {region_empty} --radius 1", E, r"not valid JSON"),
    Case("cover-region-text", "cover --region {region_text} --radius 1", E, r"not valid JSON"),
    Case("cover-region-list", "cover --region {region_list} --radius 1", E, r"GeoJSON"),
    Case("cover-region-nan", "cover --region {region_nan} --radius 1", E, r"finite|NaN|nan"),
    Case("cover-region-huge", "cover --region {region_huge} --radius 1", E, r"MAX_COORDINATE"),
    Case("cover-bowtie", "cover --region {bowtie} --radius 1", E, r"self-intersect|valid"),
    Case("cover-unknown-ext", "cover --region {region_xyz} --radius 1", E,
         r"unknown region file type"),
    Case("cover-multi-single", "cover --region {multi} --radius 1", E, r"MultiPolygon"),
    Case("cover-mode-foo", "cover --rect 1 1 --radius 1 --mode foo", E, r"invalid choice"),
    Case("cover-max-points-0", "cover --rect 1 1 --radius 1 --max-points 0", E, r"--max-points"),
    Case("cover-max-points-small", "cover --rect 10 10 --radius 1 --max-points 10", E,
         r"max_points = 10"),
    Case("cover-time-limit-neg", "cover --rect 5 5 --radius 1 --mode min --time-limit -1", E,
         r"--time-limit"),
    Case("cover-outside-paper", "cover --rect 5 5 --radius 1 --outside allow", E, r"--outside"),
    # ------------------------------------------------------------------ density
    Case("density-small", "density --sizes 1 2 --aspects 1 --check-limit 100", OK, r"limit"),
    Case("density-counts-1e30", "density --sizes 1e30 --check-limit 0", OK, r"limit"),
    Case("density-json", "density --sizes 3 --aspects 2 --json", OK, r'"density"'),
    Case("density-output", "density --sizes 3 --output {out}/d.json", OK, r"limit",
         creates=("d.json",)),
    Case("density-sizes-1e-300", "density --sizes 1e-300", E, r"area"),
    Case("density-sizes-huge-aspect", "density --sizes 1e300 --aspects 1e10", E, r"area"),
    Case("density-sizes-0", "density --sizes 0", E, r"--sizes"),
    Case("density-sizes-neg", "density --sizes -1", E, r"--sizes"),
    Case("density-sizes-nan", "density --sizes nan", E, r"--sizes"),
    Case("density-sizes-text", "density --sizes abc", E, r"--sizes must be a number"),
    Case("density-aspects-0", "density --sizes 1 --aspects 0", E, r"--aspects"),
    Case("density-radius-0", "density --radius 0", E, r"--radius"),
    Case("density-radius-huge", "density --radius 1e13 --sizes 1", E, r"MAX_COORDINATE"),
    Case("density-check-neg", "density --check-limit -1", E, r"--check-limit"),
    Case("density-check-frac", "density --check-limit 1.5", E, r"--check-limit"),
    Case("density-certify-too-many", "density --sizes 10000 --check-limit 1e12", E,
         r"max_points"),
    Case("density-output-dir", "density --sizes 1 --output {out}", E, r"is a directory",
         setup=_mkdir("")),
    Case("density-output-notdir", "density --sizes 1 --output {sq_toml}/d.json", E,
         r"not a directory|exists"),
    Case("density-output-long", "density --sizes 1 --output {out}/{long_base}.json", E,
         r"file name too long"),
    # ------------------------------------------------------------------ patrol
    Case("patrol-ok", "patrol --region {sq_geojson} --radius 2", OK, r"check\s+ok"),
    Case("patrol-json-closed", "patrol --region {sq_geojson} --radius 2 --closed --json", OK,
         r'"waypoints"'),
    Case("patrol-paper", "patrol --region {sq_toml} --radius 2 --mode paper", OK, r"centres"),
    Case("patrol-radius-0", "patrol --region {sq_geojson} --radius 0", E, r"radius"),
    Case("patrol-radius-nan", "patrol --region {sq_geojson} --radius nan", E, r"radius"),
    Case("patrol-radius-text", "patrol --region {sq_geojson} --radius abc", E, r"invalid float"),
    Case("patrol-radius-tiny", "patrol --region {sq_geojson} --radius 1e-300", E, r"max_points"),
    Case("patrol-region-missing", "patrol --region {cwd}/none.geojson --radius 2", E,
         r"not found"),
    Case("patrol-region-badutf8", "patrol --region {region_badutf8} --radius 2", E,
         r"not UTF-8"),
    Case("patrol-start-short", "patrol --region {sq_geojson} --radius 2 --start 1 2", E,
         r"expected 3 arguments"),
    Case("patrol-start-nan", "patrol --region {sq_geojson} --radius 2 --start nan 0 0", E,
         r"--start"),
    Case("patrol-start-far", "patrol --region {sq_geojson} --radius 2 --start 1e300 0 0", OK,
         r"centres"),
    Case("patrol-wheelbase-neg", "patrol --region {sq_geojson} --radius 2 --wheelbase -1", E,
         r"wheelbase"),
    Case("patrol-wheelbase-nan", "patrol --region {sq_geojson} --radius 2 --wheelbase nan", E,
         r"wheelbase"),
    Case("patrol-max-centers-0", "patrol --region {sq_geojson} --radius 2 --max-centers 0", E,
         r"--max-centers"),
    Case("patrol-max-centers-small", "patrol --region {sq_geojson} --radius 0.5 --max-centers 2",
         E, r"max_centers"),
    Case("patrol-cover-foo", "patrol --region {sq_geojson} --radius 2 --cover foo", E,
         r"invalid choice"),
    # ------------------------------------------------------------------ segment
    Case("segment-ok", "segment --scenario {seg}", OK, r"status"),
    Case("segment-json", "segment --scenario {seg} --json --dt 0.5", OK, r'"trajectory"'),
    Case("segment-solver", "segment --scenario {seg} --solver interval --dt 0.5", OK,
         r"min clearance"),
    Case("segment-dt-huge", "segment --scenario {seg} --dt 1e300", OK, r"samples\s+2 "),
    Case("segment-dt-0", "segment --scenario {seg} --dt 0", E, r"dt must be finite and > 0"),
    Case("segment-dt-neg", "segment --scenario {seg} --dt -1", E, r"dt"),
    Case("segment-dt-nan", "segment --scenario {seg} --dt nan", E, r"dt"),
    Case("segment-dt-tiny", "segment --scenario {seg} --dt 1e-9", E, r"at most 1000000"),
    Case("segment-solver-dt-tiny", "segment --scenario {seg} --solver interval --dt 1e-9", E,
         r"MAX_LEG_SAMPLES"),
    Case("segment-solver-foo", "segment --scenario {seg} --solver foo", E, r"invalid choice"),
    Case("segment-missing", "segment --scenario {cwd}/none.toml", E, r"not found"),
    Case("segment-dir", "segment --scenario {adir}", E, r"is a directory"),
    Case("segment-long", "segment --scenario {long}", E, r"file name too long"),
    Case("segment-badutf8", "segment --scenario {scen_badutf8}", E, r"not UTF-8"),
    Case("segment-invalid-toml", "segment --scenario {scen_invalid}", E, r"invalid TOML"),
    Case("segment-deep-toml", "segment --scenario {scen_deep}", E, r"nested too deeply|TOML"),
    Case("segment-unknown-key", "segment --scenario {scen_unknown_key}", E, r"planner2"),
    Case("segment-patrol-scenario", "segment --scenario {patrol}", E, r"no \[segment\]"),
    Case("segment-planner-solver-foo", "segment --scenario {seg_solver_foo}", E,
         r"planner.solver: expected one of"),
    Case("segment-samples-huge", "segment --scenario {seg_samples_huge}", E, r"<= 100000"),
    Case("segment-samples-float", "segment --scenario {seg_samples_float}", E,
         r"expected an integer"),
    Case("segment-samples-2", "segment --scenario {seg_samples_2} --solver interval", E,
         r">= 3"),
    Case("segment-start-nan", "segment --scenario {seg_start_nan}", E, r"segment.start"),
    Case("segment-start-inf", "segment --scenario {seg_start_inf}", E, r"segment.start"),
    Case("segment-goal-behind", "segment --scenario {seg_goal_behind}", E, r"segment"),
    Case("segment-max-steer", "segment --scenario {seg_steer}", E, r"robot.max_steer"),
    Case("segment-duration-0", "segment --scenario {seg_duration_0}", E, r"segment.duration"),
    Case("segment-duration-huge", "segment --scenario {seg_duration_huge}", E, r"samples|dt"),
    Case("segment-radius-neg", "segment --scenario {seg_radius_neg}", E, r"robot.radius"),
    Case("segment-name-int", "segment --scenario {seg_name_int}", E, r"name"),
    Case("segment-obstacle-nan", "segment --scenario {seg_obstacle_nan}", E, r"obstacles"),
    # ------------------------------------------------------------------ simulate
    Case("simulate-json", "simulate --scenario {patrol} --json {out}/r.json", OK, r"",
         creates=("r.json", "r.csv", "r.geojson")),
    Case("simulate-over-input", "simulate --scenario {patrol} --json {patrol}", E,
         r"is the input file"),
    Case("simulate-csv-over-input", "simulate --scenario {patrol} --json {out}/r.json "
         "--csv {patrol}", E, r"--csv .* is the input file"),
    Case("simulate-over-region", "simulate --scenario {pat_geojson} --json {out}/r.json "
         "--geojson {sq_geojson}", E, r"is the input file"),
    Case("simulate-outputs-collide", "simulate --scenario {patrol} --json {out}/r.json "
         "--geojson {out}/r.json", E, r"same file"),
    Case("simulate-out-notdir", "simulate --scenario {patrol} --json {sq_toml}/r.json", E,
         r"not a directory|exists"),
    Case("simulate-out-dir", "simulate --scenario {patrol} --json {out}", E, r"is a directory",
         setup=_mkdir("")),
    Case("simulate-seed-neg", "simulate --scenario {patrol} --seed -1", E,
         r"--seed must be an integer >= 0"),
    Case("simulate-seed-text", "simulate --scenario {patrol} --seed abc", E, r"--seed"),
    Case("simulate-seed-frac", "simulate --scenario {patrol} --seed 1.5", E, r"--seed"),
    Case("simulate-solver-foo", "simulate --scenario {patrol} --solver foo", E,
         r"invalid choice"),
    Case("simulate-missing", "simulate --scenario {cwd}/none.toml", E, r"not found"),
    Case("simulate-badutf8", "simulate --scenario {scen_badutf8}", E, r"not UTF-8"),
    Case("simulate-builtin-bad", "simulate --scenario builtin:../x.toml", E, r"builtin"),
    Case("simulate-segment-scenario", "simulate --scenario {seg}", E, r"no \[region\]"),
    Case("simulate-start-far", "simulate --scenario {pat_start_far}", E,
         r"cannot reach it within simulation.max_time"),
    Case("simulate-dt-tiny", "simulate --scenario {pat_dt_tiny}", E, r"MAX_SIMULATION_SAMPLES"),
    Case("simulate-max-time-huge", "simulate --scenario {pat_max_time_huge}", E,
         r"MAX_SIMULATION_SAMPLES"),
    Case("simulate-random-many", "simulate --scenario {pat_random_many}", E, r"<= 10000"),
    Case("simulate-random-float", "simulate --scenario {pat_random_float}", E,
         r"expected an integer"),
    Case("simulate-random-seed-neg", "simulate --scenario {pat_random_seed_neg}", E, r">= 0"),
    Case("simulate-planner-solver-foo", "simulate --scenario {pat_solver_foo}", E,
         r"planner.solver"),
    Case("simulate-bowtie", "simulate --scenario {pat_bowtie}", E, r"region"),
    Case("simulate-radius-tiny", "simulate --scenario {pat_radius_tiny}", E, r"max_points"),
    Case("simulate-region-missing", "simulate --scenario {pat_geojson_missing}", E,
         r"not found"),
    # ------------------------------------------------------------------ run
    Case("run-experiment", "run {exp} --out {out} --no-progress", OK, r"3/3 recorded",
         creates=("fz.jsonl",)),
    Case("run-single-scenario", "run {seg} --out {out} --no-progress --json", OK, r'"total": ?1'),
    Case("run-resume-torn", "run {exp} --out {out} --no-progress", OK, r"1 new",
         setup=_copy("rec_torn", "fz.jsonl")),
    Case("run-missing", "run {cwd}/none.toml --out {out}", E, r"not found"),
    Case("run-dir", "run {adir} --out {out}", E, r"is a directory"),
    Case("run-badutf8", "run {exp_badutf8} --out {out}", E, r"not UTF-8"),
    Case("run-deep-toml", "run {exp_deep} --out {out}", E, r"nested too deeply|TOML"),
    Case("run-long-name", "run {long} --out {out}", E, r"file name too long"),
    Case("run-seeds-huge", "run {exp_seeds_huge} --out {out}", E, r"limit of 100000 runs"),
    Case("run-grid-huge", "run {exp_grid_huge} --out {out}", E, r"limit of 100000 runs"),
    Case("run-seeds-neg", "run {exp_seeds_neg} --out {out}", E, r"seeds must be integers >= 0"),
    Case("run-seed-start-neg", "run {exp_seed_start_neg} --out {out}", E, r"seeds.start"),
    Case("run-name-slash", "run {exp_name_slash} --out {out}", E, r"experiment.name"),
    Case("run-name-nul", "run {exp_name_nul} --out {out}", E, r"experiment.name"),
    Case("run-name-dots", "run {exp_name_dots} --out {out}", E, r"not starting with '.'"),
    Case("run-name-long", "run {exp_name_long} --out {out}", E, r"at most 120 characters"),
    Case("run-scenario-name-slash", "run {pat_name_slash} --out {out}", E,
         r"scenario's name"),
    Case("run-scenario-name-nul", "run {pat_name_nul} --out {out}", E, r"scenario's name"),
    Case("run-scenario-name-long", "run {pat_name_long} --out {out}", E, r"scenario's name"),
    Case("run-scenario-name-dots", "run {pat_name_dots} --out {out}", E, r"scenario's name"),
    Case("run-kind-bad", "run {exp_kind_bad} --out {out}", E, r"unknown run kind"),
    Case("run-solver-foo", "run {exp_solver_foo} --out {out}", E, r"unknown solver"),
    Case("run-scenario-missing", "run {exp_missing_scen} --out {out}", E, r"not found"),
    Case("run-scenario-dir", "run {exp_dir_scen} --out {out}", E, r"is a directory"),
    Case("run-unknown-top", "run {exp_unknown_top} --out {out}", E, r"unknown top-level"),
    Case("run-jobs-neg", "run {exp} --out {out} --jobs -1", E, r"--jobs"),
    Case("run-jobs-text", "run {exp} --out {out} --jobs many", E, r"--jobs"),
    Case("run-max-runs-neg", "run {exp} --out {out} --max-runs -1", E, r"--max-runs"),
    Case("run-max-total-0", "run {exp} --out {out} --max-total 0", E, r"--max-total"),
    Case("run-max-total-small", "run {exp} --out {out} --max-total 2", E,
         r"limit of 2 runs"),
    Case("run-records-notes", "run {exp} --out {out}", E, r"line 1 is not a JSON run record",
         setup=_write("fz.jsonl", "my notes\n"), keep=("fz.jsonl",)),
    Case("run-records-notes-unterminated", "run {exp} --out {out}", E,
         r"not a record cut short", setup=_write("fz.jsonl", "my notes"), keep=("fz.jsonl",)),
    Case("run-records-symlink-to-notes", "run {exp} --out {out}", E, r"not a JSON run record",
         setup=_link("notes", "fz.jsonl"), keep=("fz.jsonl",)),
    Case("run-records-object", "run {exp} --out {out}", E, r"no 'run_id' string",
         setup=_copy("json_object", "fz.jsonl"), keep=("fz.jsonl",)),
    Case("run-records-bad-then-valid", "run {exp} --out {out}", E, r"line 2",
         setup=_copy("rec_bad_then_valid_unterminated", "fz.jsonl"), keep=("fz.jsonl",)),
    Case("run-records-wrong-types", "run {exp} --out {out}", E, r"'timings' is str",
         setup=_copy("rec_wrong_types", "fz.jsonl"), keep=("fz.jsonl",)),
    Case("run-records-dir", "run {exp} --out {out}", E, r"is a directory",
         setup=_mkdir("fz.jsonl")),
    Case("run-errors-file-notes", "run {exp} --out {out}", OK, r"3/3",
         setup=_write("fz.errors.jsonl", "notes\n"), keep=("fz.errors.jsonl",)),
    Case("run-out-is-file", "run {exp} --out {sq_toml}", E, r"exists and is not a directory"),
    Case("run-records-over-input", "run {exp_self} --out {root}", E, r"is the input file"),
    # ------------------------------------------------------------------ report
    Case("report-rebuild", "report --rebuild-only --experiment {exp} --out {out} --no-progress",
         OK, r"wrote", setup=_copy("records", "records/fz.jsonl"),
         creates=("report.pdf", "report.json")),
    Case("report-rebuild-torn", "report --rebuild-only --experiment {exp} --out {out}", OK,
         r"wrote", setup=_copy("rec_torn", "records/fz.jsonl")),
    Case("report-no-records", "report --rebuild-only --experiment {exp} --out {out}", E,
         r"no records file"),
    Case("report-bad-then-valid", "report --rebuild-only --experiment {exp} --out {out}", E,
         r"line 2", setup=_copy("rec_bad_then_valid_unterminated", "records/fz.jsonl")),
    Case("report-bad-middle", "report --rebuild-only --experiment {exp} --out {out}", E,
         r"line 2", setup=_copy("rec_bad_middle", "records/fz.jsonl")),
    Case("report-wrong-types", "report --rebuild-only --experiment {exp} --out {out}", E,
         r"'timings' is str", setup=_copy("rec_wrong_types", "records/fz.jsonl")),
    Case("report-artifact-escape", "report --rebuild-only --experiment {exp} --out {out}", E,
         r"artifacts/<name>.json", setup=_copy("rec_artifact_escape", "records/fz.jsonl")),
    Case("report-rows-str", "report --rebuild-only --experiment {exp} --out {out}", E,
         r"section 'density'", setup=_copy("rec_result_rows_str", "records/fz.jsonl")),
    Case("report-notes", "report --rebuild-only --experiment {exp} --out {out}", E,
         r"not a JSON run record", setup=_copy("notes", "records/fz.jsonl"),
         keep=("records/fz.jsonl",)),
    Case("report-experiment-missing", "report --rebuild-only --experiment {cwd}/x.toml", E,
         r"not found"),
    Case("report-experiment-badutf8", "report --experiment {exp_badutf8} --out {out}", E,
         r"not UTF-8"),
    Case("report-jobs-neg", "report --experiment {exp} --out {out} --jobs -1", E, r"--jobs"),
    Case("report-max-total-0", "report --experiment {exp} --out {out} --max-total 0", E,
         r"--max-total"),
    Case("report-out-is-file", "report --experiment {exp} --out {sq_toml}", E,
         r"exists and is not a directory"),
    Case("report-manifest-over-input", "report --rebuild-only --experiment {exp_report_json} "
         "--out {root}", E, r"is the input file"),
    # ------------------------------------------------------------------ compare
    Case("compare-ok", "compare --suite {suite} --out {out} --quiet", OK, r"interval",
         creates=("records.jsonl", "summary.json", "summary.txt")),
    Case("compare-resume-torn", "compare --suite {suite} --out {out} --quiet --json", OK,
         r'"scenarios": ?1', setup=_write("records.jsonl", '{"scenario": "fr')),
    Case("compare-records-notes", "compare --suite {suite} --out {out}", E,
         r"not a JSON comparison record", setup=_write("records.jsonl", "notes\n"),
         keep=("records.jsonl",)),
    Case("compare-records-notes-unterminated", "compare --suite {suite} --out {out}", E,
         r"cut short", setup=_write("records.jsonl", "notes"), keep=("records.jsonl",)),
    Case("compare-missing", "compare --suite {cwd}/none.toml --out {out}", E, r"not found"),
    Case("compare-badutf8", "compare --suite {suite_badutf8} --out {out}", E, r"not UTF-8"),
    Case("compare-invalid-toml", "compare --suite {scen_invalid} --out {out}", E,
         r"not valid TOML"),
    Case("compare-solver-foo", "compare --suite {suite_solver_foo} --out {out}", E,
         r"unknown solver 'foo'"),
    Case("compare-solver-list", "compare --suite {suite_solver_list} --out {out}", E,
         r"unknown solver"),
    Case("compare-generate-huge", "compare --suite {suite_generate_huge} --out {out}", E,
         r"generate.count"),
    Case("compare-case-missing", "compare --suite {suite_case_missing} --out {out}", E,
         r"not found"),
    Case("compare-solvers-subset-foo", "compare --suite {suite} --out {out} --solvers foo", E,
         r"--solvers"),
    Case("compare-limit-neg", "compare --suite {suite} --out {out} --limit -1", E, r"--limit"),
    Case("compare-limit-text", "compare --suite {suite} --out {out} --limit x", E, r"--limit"),
    Case("compare-dt-0", "compare --suite {suite} --out {out} --dt 0", E, r"--dt"),
    Case("compare-dt-tiny", "compare --suite {suite} --out {out} --dt 1e-9", E,
         r"MAX_LEG_SAMPLES"),
    Case("compare-out-is-file", "compare --suite {suite} --out {sq_toml}", E,
         r"exists and is not a directory"),
    Case("compare-summary-over-input", "compare --suite {root}/summary.json --out {root}", E,
         r"not found"),
    # ------------------------------------------------------------------ animate
    Case("animate-ok", "animate {run} --out {out}/a.gif --frames 3 --dpi 10", OK, r"wrote",
         creates=("a.gif",)),
    Case("animate-frames-huge", "animate {run} --out {out}/a.gif --frames 100000000", E,
         r"--max-memory"),
    Case("animate-dpi-huge", "animate {run} --out {out}/a.gif --dpi 100000", E, r"MAX_DPI"),
    Case("animate-dpi-0", "animate {run} --out {out}/a.gif --dpi 0", E, r"--dpi"),
    Case("animate-fps-0", "animate {run} --out {out}/a.gif --fps 0", E, r"--fps"),
    Case("animate-frames-1", "animate {run} --out {out}/a.gif --frames 1", E, r"--frames"),
    Case("animate-frames-text", "animate {run} --out {out}/a.gif --frames many", E,
         r"--frames"),
    Case("animate-max-memory-0", "animate {run} --out {out}/a.gif --max-memory 0", E,
         r"--max-memory"),
    Case("animate-missing", "animate {cwd}/none.json --out {out}/a.gif", E, r"not found"),
    Case("animate-badutf8", "animate {run_badutf8} --out {out}/a.gif", E, r"not UTF-8"),
    Case("animate-deep", "animate {run_deep} --out {out}/a.gif", E, r"nested too deeply"),
    Case("animate-list", "animate {run_list} --out {out}/a.gif", E, r"not a run document"),
    Case("animate-not-doc", "animate {run_not_doc} --out {out}/a.gif", E, r"not a run document"),
    Case("animate-bad-types", "animate {run_bad_types} --out {out}/a.gif", E, r"trajectory.t"),
    Case("animate-bad-obstacle", "animate {run_bad_obstacle} --out {out}/a.gif", E,
         r"obstacles\[0\]"),
    Case("animate-bad-region", "animate {run_bad_region} --out {out}/a.gif", E, r"region"),
    Case("animate-over-input", "animate {run} --out {run}", E, r"is the input file"),
    Case("animate-out-dir", "animate {run} --out {out}", E, r"is a directory", setup=_mkdir("")),
    Case("animate-out-notdir", "animate {run} --out {sq_toml}/a.gif", E,
         r"not a directory|exists"),
    # ------------------------------------------------------------------ bench
    Case("bench-results", "bench --results {bench}", OK, r"quick profile"),
    Case("bench-results-json", "bench --results {bench} --json", OK, r'"schema"'),
    Case("bench-merge", "bench --results {bench} {bench2} --out {out}", OK, r"quick profile",
         creates=("bench-quick.json",)),
    Case("bench-merge-over-input", "bench --results {bench_quick} {bench} --out {root}", E,
         r"is the input file"),
    Case("bench-max-disks-nan", "bench --max-disks nan --suite scaling --out {out}", E,
         r"--max-disks"),
    Case("bench-max-disks-0", "bench --max-disks 0 --suite scaling --out {out}", E,
         r"--max-disks"),
    Case("bench-max-disks-huge", "bench --max-disks 1e12 --suite scaling --out {out}", E,
         r"MAX_LATTICE_POINTS"),
    Case("bench-max-disks-text", "bench --max-disks many --out {out}", E, r"--max-disks"),
    Case("bench-results-missing", "bench --results {cwd}/none.json", E, r"not found"),
    Case("bench-results-badutf8", "bench --results {run_badutf8}", E, r"not UTF-8"),
    Case("bench-results-deep", "bench --results {run_deep}", E, r"nested too deeply"),
    Case("bench-results-other", "bench --results {bench_other}", E, r"not a bench result"),
    Case("bench-results-bad-ratios", "bench --results {bench_bad_ratios}", E, r"'ratios'"),
    Case("bench-results-bad-suites", "bench --results {bench_bad_suites}", E,
         r"fields expected"),
    Case("bench-check-bad-baseline", "bench --results {bench} --check --baseline {baseline_bad}",
         E, r"not valid JSON"),
    Case("bench-suite-foo", "bench --suite foo", E, r"invalid choice"),
    Case("bench-profile-foo", "bench --profile foo", E, r"invalid choice"),
]
