"""``ptinto-opt compare``: the optimiser against the literal baseline and lift = 25 cm."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..fileio import atomic_write_text
from ..ground import load_terrain
from ..methods import BASELINES, run_method
from ..metrics import run_metrics
from ..run import RunResult, certify_and_export
from .options import add_run_options, check_paces, start_xy
from .plan import run_optimiser

COMPARE_COLUMNS = ("method", "status", "paces", "distance_m", "mean_stride_m",
                   "best_stride_m", "min_margin_m", "mean_angle_offset_deg",
                   "actuator_travel_m", "a1_travel_deg", "wall_time_s", "median_pace_time_s",
                   "time_per_m_s")
HEADS = ("method", "status", "paces", "dist m", "mean stride m", "best stride m",
         "min margin cm", "mean |A-mid| deg", "act. travel m", "A1 travel deg",
         "plan s", "median s/pace", "s per m")


def format_table(rows: list[dict]) -> str:
    """A plain-text table of comparison rows."""
    cells = [list(HEADS)]
    for r in rows:
        vals = []
        for k in COMPARE_COLUMNS:
            v = r[k]
            if k == "min_margin_m":
                v = f"{100 * v:.1f}"
            elif isinstance(v, float):
                v = f"{v:.3f}" if abs(v) < 100 else f"{v:.0f}"
            vals.append(str(v))
        cells.append(vals)
    widths = [max(len(c[i]) for c in cells) for i in range(len(HEADS))]
    lines = ["  ".join(c[i].ljust(widths[i]) for i in range(len(HEADS))) for c in cells]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)


def compare(args: argparse.Namespace, terrain, out: Path, quiet: bool = False
            ) -> tuple[list[dict], list[RunResult]]:
    """Run the optimiser, the literal baseline and the baseline with lift = 25 cm."""
    start = start_xy(args, terrain)
    result, record = run_optimiser(args, terrain, out / "optimised", quiet)
    runs, records = [result], [record]
    kwargs = {} if args.paces is None else {"max_paces": args.paces}
    for method in BASELINES:  # the optimiser ran above, with its progress and notes
        r = run_method(method, terrain, start_xy=start, goal_x=args.goal_x_m, **kwargs)
        records.append(certify_and_export(r, terrain, out / r.method))
        runs.append(r)
    rows = []
    for r, rec in zip(runs, records, strict=True):
        row = run_metrics(r, rec["min_stability_margin_m"])
        row["status"] = rec["status"]  # check_failed where the checker refused it
        rows.append(row)
    return rows, runs


def cmd_compare(args: argparse.Namespace) -> int:
    check_paces(args)
    terrain = load_terrain(args.terrain)
    rows, runs = compare(args, terrain, args.out, args.quiet)
    csv_lines = [",".join(COMPARE_COLUMNS)]
    csv_lines += [",".join(str(r[k]) for k in COMPARE_COLUMNS) for r in rows]
    atomic_write_text(args.out / "comparison.csv", "\n".join(csv_lines) + "\n")
    table = format_table(rows)
    atomic_write_text(args.out / "comparison.txt", table + "\n")
    from ..viz import plot_comparison  # deferred: matplotlib

    pictures = plot_comparison({r.method: r.trajectory for r in runs}, terrain, args.out)
    print(f"comparison on {terrain.name}:")
    print(table)
    print(f"wrote {args.out / 'comparison.csv'}, " + ", ".join(str(p) for p in pictures))
    return 1 if any(r["status"] == "check_failed" for r in rows) else 0


def register(sub) -> None:
    p = sub.add_parser("compare", help="optimiser vs the literal baseline and the "
                                       "baseline with lift = 25 cm")
    add_run_options(p)
    p.set_defaults(func=cmd_compare)
