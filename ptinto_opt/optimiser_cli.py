"""``ptinto-opt plan`` and ``ptinto-opt compare``: the optimiser from the command line."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

COMPARE_COLUMNS = ("method", "status", "paces", "distance_m", "mean_stride_m",
                   "best_stride_m", "min_margin_m", "mean_angle_offset_deg",
                   "actuator_travel_m", "a1_travel_deg", "wall_time_s", "median_pace_time_s",
                   "time_per_m_s")


def run_optimiser(args: argparse.Namespace, terrain, out: Path, quiet: bool) -> tuple:
    from .cli import _progress, _start
    from .optimiser.planner import plan, prepare
    from .run import certify_and_export

    def note() -> None:
        if not quiet:
            print("ptinto-opt: compiling the optimiser's evaluations for this machine "
                  "(once, about a minute)", file=sys.stderr)

    prepare(on_compile=note)
    result = plan(terrain, start_xy=_start(args, terrain), goal_x=args.goal_x_m,
                  max_paces=args.paces, progress=_progress(quiet, "optimiser"))
    if not quiet:
        print(file=sys.stderr)
    return result, certify_and_export(result, terrain, out)


def cmd_plan(args: argparse.Namespace) -> int:
    from .cli import _check_paces, _print_summary
    from .ground import load_terrain

    _check_paces(args)
    terrain = load_terrain(args.terrain)
    _, record = run_optimiser(args, terrain, args.out, args.quiet)
    _print_summary(record)
    print(f"  wrote {' and '.join(record['files'])}")
    return 0 if record["status"] != "check_failed" else 1


def format_table(rows: list[dict]) -> str:
    """A plain-text table of comparison rows."""
    heads = ["method", "status", "paces", "dist m", "mean stride m", "best stride m",
             "min margin cm", "mean |A-mid| deg", "act. travel m", "A1 travel deg",
             "plan s", "median s/pace", "s per m"]
    keys = list(COMPARE_COLUMNS)
    cells = [heads]
    for r in rows:
        vals = []
        for k in keys:
            v = r[k]
            if k == "min_margin_m":
                v = f"{100 * v:.1f}"
            elif isinstance(v, float):
                v = f"{v:.3f}" if abs(v) < 100 else f"{v:.0f}"
            vals.append(str(v))
        cells.append(vals)
    widths = [max(len(c[i]) for c in cells) for i in range(len(heads))]
    lines = ["  ".join(c[i].ljust(widths[i]) for i in range(len(heads))) for c in cells]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)


def compare(args: argparse.Namespace, terrain, out: Path, quiet: bool = False
            ) -> tuple[list[dict], list]:
    """Run the optimiser, the literal baseline and the baseline with lift = 25 cm."""
    from .cli import _start
    from .methods import BASELINES, run_method
    from .metrics import run_metrics
    from .run import certify_and_export

    start = _start(args, terrain)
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
    from .cli import _check_paces
    from .fileio import atomic_write_text
    from .ground import load_terrain

    _check_paces(args)
    terrain = load_terrain(args.terrain)
    rows, runs = compare(args, terrain, args.out, args.quiet)
    csv_lines = [",".join(COMPARE_COLUMNS)]
    csv_lines += [",".join(str(r[k]) for k in COMPARE_COLUMNS) for r in rows]
    atomic_write_text(args.out / "comparison.csv", "\n".join(csv_lines) + "\n")
    table = format_table(rows)
    atomic_write_text(args.out / "comparison.txt", table + "\n")
    from .viz.compare import plot_comparison

    pictures = plot_comparison({r.method: r.trajectory for r in runs}, terrain, args.out)
    print(f"comparison on {terrain.name}:")
    print(table)
    print(f"wrote {args.out / 'comparison.csv'}, " + ", ".join(str(p) for p in pictures))
    return 1 if any(r["status"] == "check_failed" for r in rows) else 0


def register(sub, name: str) -> None:
    from .cli import _add_run_options

    if name == "plan":
        p = sub.add_parser("plan", help="plan with the optimiser (certified by the checker)")
        _add_run_options(p)
        p.set_defaults(func=cmd_plan)
    elif name == "compare":
        p = sub.add_parser("compare", help="optimiser vs the literal baseline and the "
                                           "baseline with lift = 25 cm")
        _add_run_options(p)
        p.set_defaults(func=cmd_compare)
