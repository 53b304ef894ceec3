"""``ptinto-opt compare``: the optimiser against the literal baseline and lift = 25 cm."""

from __future__ import annotations

import argparse
from pathlib import Path

from ptinto_opt.cli.export import MCAP_NAME, add_mcap_option, check_mcap, mcap_beside
from ptinto_opt.cli.options import (
    add_goal_options,
    add_run_options,
    check_paces,
    goal_of,
    start_heading,
    start_xy,
)
from ptinto_opt.cli.plan import add_optimiser_options, planner_params, run_optimiser
from ptinto_opt.cli.survey import terrain_of, write_survey_outputs
from ptinto_opt.fileio import atomic_write_text, output_set
from ptinto_opt.planners.methods import BASELINES, baseline_toward
from ptinto_opt.planners.optimiser.params import PlannerParams
from ptinto_opt.runs.export import RUN_FILES, certify_and_export
from ptinto_opt.runs.metrics import run_metrics
from ptinto_opt.runs.result import RunResult
from ptinto_opt.statics.loads import Loads
from ptinto_opt.statics.stream import StaticsStream

# PTINTO.md section 8's figures of each run, from its summary (statics are timed apart:
# the planning times leave them out).
STATICS_FIGURES = ("actuator_work_J", "cost_of_transport", "peak_hip_force_N",
                   "peak_knee_force_N", "peak_a1_torque_Nm")
COMPARE_COLUMNS = ("method", "status", "paces", "distance_m", "path_length_m",
                   "heading_deg", "mean_stride_m",
                   "best_stride_m", "min_margin_m", "mean_angle_offset_deg",
                   "actuator_travel_m", "a1_travel_deg", "wall_time_s", "median_pace_time_s",
                   "time_per_m_s", *STATICS_FIGURES)
HEADS = ("method", "status", "paces", "dist m", "path m", "heading deg", "mean stride m",
         "best stride m",
         "min margin cm", "mean |A-mid| deg", "act. travel m", "A1 travel deg",
         "plan s", "median s/pace", "s per m", "work J", "CoT", "peak hip N", "peak knee N",
         "peak A1 N m")
# What compare writes in --out (the three runs in a directory each).
COMPARE_FILES = ("comparison.csv", "comparison.txt", "compare_*.png", "*/forces.png",
                 *(f"*/{name}" for name in RUN_FILES))


def format_table(rows: list[dict]) -> str:
    """A plain-text table of comparison rows."""
    cells = [list(HEADS)]
    for r in rows:
        vals = []
        for k in COMPARE_COLUMNS:
            v = r[k]
            if v is None:  # a figure per metre of less than 1 cm of path
                v = "-"
            elif k == "min_margin_m":
                v = f"{100 * v:.1f}"
            elif v is None:
                v = "-"
            elif isinstance(v, float):
                v = f"{v:.3f}" if abs(v) < 100 else f"{v:.0f}"
            vals.append(str(v))
        cells.append(vals)
    widths = [max(len(c[i]) for c in cells) for i in range(len(HEADS))]
    lines = ["  ".join(c[i].ljust(widths[i]) for i in range(len(HEADS))) for c in cells]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)


def compare(args: argparse.Namespace, terrain, params: PlannerParams, quiet: bool = False
            ) -> list[RunResult]:
    """Run the optimiser (with ``params``), the literal baseline and the baseline with
    lift = 25 cm."""
    start = start_xy(args, terrain)
    goal, heading = goal_of(args, terrain, start), start_heading(args)
    runs = [run_optimiser(args, terrain, quiet, params, start=start)]
    for method in BASELINES:  # the optimiser ran above, with its progress and notes
        runs.append(baseline_toward(method, terrain, start, goal, heading, args.paces))
    return runs


def export(runs: list[RunResult], terrain, out: Path, stage: Path,
           loads: Loads | None = None, mcap: bool = False) -> tuple[list[dict], str, list[str]]:
    """Write the runs (their statics with ``loads``; with ``mcap`` each certified run's
    trajectory.mcap too; on a survey each run's blocks, map frame, GeoJSON and overview,
    as ``plan`` writes them), the comparison table and the plots into ``stage`` (to become
    ``out``); the comparison rows, the table and the plots' names."""
    rows = []
    for r in runs:
        rec = certify_and_export(r, terrain, out / r.method, into=stage / r.method,
                                 loads=loads, then=lambda where, record:
                                 write_survey_outputs(where, record, terrain))
        if mcap:
            mcap_beside(stage / r.method, rec, terrain)
        row = run_metrics(r, rec["min_stability_margin_m"])
        row["status"] = rec["status"]  # check_failed where the checker refused it
        row.update({k: rec.get(k) for k in STATICS_FIGURES})
        rows.append(row)
    csv_lines = [",".join(COMPARE_COLUMNS)]
    csv_lines += [",".join("" if r[k] is None else str(r[k]) for k in COMPARE_COLUMNS)
                  for r in rows]
    atomic_write_text(stage / "comparison.csv", "\n".join(csv_lines) + "\n")
    table = format_table(rows)
    atomic_write_text(stage / "comparison.txt", table + "\n")
    from ptinto_opt.viz import plot_comparison, plot_forces  # deferred: matplotlib

    # The runs' statics again for the pictures (milliseconds; the files have them too).
    loaded = {r.method: StaticsStream(loads).add(r.trajectory, strict=False) for r in runs}
    routes = {r.method: r.extra["route"] for r in runs if r.extra.get("route")}
    pictures = plot_comparison(loaded, terrain, stage, {
        r.method: row["cost_of_transport"] for r, row in zip(runs, rows, strict=True)},
        routes=routes or None)
    for r, row in zip(runs, rows, strict=True):
        cot = "-" if row["cost_of_transport"] is None else f"{row['cost_of_transport']:.3f}"
        plot_forces(loaded[r.method], stage / r.method / "forces.png",
                    f"{r.method} on {terrain.name}: actuator loads along the run (cost of "
                    f"transport {cot})")
    return rows, table, [p.name for p in pictures]


def cmd_compare(args: argparse.Namespace) -> int:
    check_paces(args, COMPARE_FILES)
    check_mcap(args)
    params = planner_params(args)  # a bad value before the terrain is read
    loads = params.loads
    terrain = terrain_of(args)
    runs = compare(args, terrain, params, args.quiet)
    with output_set(args.out, COMPARE_FILES) as stage:  # the whole set, or nothing
        rows, table, pictures = export(runs, terrain, args.out, stage, loads, args.mcap)
    print(f"comparison on {terrain.name}:")
    print(table)
    print(f"wrote {args.out / 'comparison.csv'}, {args.out / 'comparison.txt'}, "
          + ", ".join(str(args.out / p) for p in pictures)
          + "; each run's trajectory, summary.json and forces.png"
          + (f" (and {MCAP_NAME} where certified)" if args.mcap else "")
          + f" in {args.out}/METHOD/")
    return 1 if any(r["status"] == "check_failed" for r in rows) else 0


def register(sub) -> None:
    p = sub.add_parser("compare", help="optimiser vs the literal baseline and the "
                                       "baseline with lift = 25 cm")
    add_run_options(p)
    add_goal_options(p)
    add_optimiser_options(p)
    add_mcap_option(p)
    p.set_defaults(func=cmd_compare)
