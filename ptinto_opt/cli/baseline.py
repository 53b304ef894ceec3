"""``ptinto-opt baseline``: walk with the paper's stepwise method."""

from __future__ import annotations

import argparse
from pathlib import Path

from ptinto_opt.cli.options import (
    add_heading_option,
    add_run_options,
    check_paces,
    end_progress,
    finite_float,
    progress,
    report_run,
    start_heading,
    start_xy,
)
from ptinto_opt.cli.survey import terrain_of, write_survey_outputs
from ptinto_opt.errors import PtintoError
from ptinto_opt.planners.baseline import walk_stepwise
from ptinto_opt.runs.export import certify_and_export
from ptinto_opt.statics.loads import Loads


def run_baseline(args: argparse.Namespace, terrain, lift: float | None, out: Path,
                 quiet: bool, loads: Loads | None = None) -> dict:
    """Walk ``terrain`` with the stepwise method, certify and export to ``out``."""
    result = walk_stepwise(terrain, start_xy=start_xy(args, terrain), goal_x=args.goal_x_m,
                           max_paces=args.paces, lift=lift,
                           progress=progress(quiet, "baseline"),
                           start_heading=start_heading(args))
    end_progress(quiet)
    return certify_and_export(result, terrain, out, loads=loads, then=lambda stage, record:
                              write_survey_outputs(stage, record, terrain))


def cmd_baseline(args: argparse.Namespace) -> int:
    loads = check_paces(args)
    terrain = terrain_of(args)
    lift = None if args.lift_cm is None else args.lift_cm / 100.0
    if lift is not None and lift <= 0:
        raise PtintoError(f"--lift-cm must be positive, got {args.lift_cm}")
    return report_run(run_baseline(args, terrain, lift, args.out, args.quiet, loads))


def register(sub) -> None:
    p = sub.add_parser("baseline", help="walk with the paper's stepwise method")
    add_run_options(p)
    add_heading_option(p)
    p.add_argument("--lift-cm", type=finite_float, default=None,
                   help="documented deviation: end the raise once every swing foot is this "
                        "high [cm] (default: the paper's literal raise to the range limits)")
    p.set_defaults(func=cmd_baseline)
