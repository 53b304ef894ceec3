"""``ptinto-opt plan``: plan with the optimiser (certified by the checker)."""

from __future__ import annotations

import argparse
import sys

from ..ground import load_terrain
from ..run import RunResult, stream_and_export
from .options import add_run_options, check_paces, end_progress, progress, report_run, start_xy


def run_optimiser(args: argparse.Namespace, terrain, quiet: bool, sink=None,
                  start: tuple[float, float] | None = None) -> RunResult:
    """Plan ``terrain`` with the optimiser (its final rows to ``sink`` as it goes) from
    ``start`` (default: the checked start of ``args``)."""
    from ..optimiser import plan, prepare  # deferred: casadi

    def note() -> None:
        if not quiet:
            print("ptinto-opt: compiling the optimiser's evaluations for this machine "
                  "(once, a few minutes)", file=sys.stderr)

    if start is None:
        start = start_xy(args, terrain)  # checked before the compile it may need
    prepare(on_compile=note)
    result = plan(terrain, start_xy=start, goal_x=args.goal_x_m,
                  max_paces=args.paces, progress=progress(quiet, "optimiser"), sink=sink)
    end_progress(quiet)
    return result


def cmd_plan(args: argparse.Namespace) -> int:
    loads = check_paces(args)
    terrain = load_terrain(args.terrain)
    # Streamed: rows are certified and written as they become final (flat memory).
    record = stream_and_export(lambda sink: run_optimiser(args, terrain, args.quiet, sink),
                               terrain, args.out, loads)
    return report_run(record)


def register(sub) -> None:
    p = sub.add_parser("plan", help="plan with the optimiser (certified by the checker)")
    add_run_options(p)
    p.set_defaults(func=cmd_plan)
