"""``ptinto-opt run LIST``: run a movement list and export it like a planner's run."""

from __future__ import annotations

import argparse
from pathlib import Path

from ptinto_opt.cli.options import (
    TERRAIN_HELP,
    add_heading_option,
    add_import_options,
    add_load_options,
    add_start_and_output_options,
    check_out,
    end_progress,
    loads_of,
    progress,
    report_run,
    start_heading,
    start_xy,
)
from ptinto_opt.cli.survey import terrain_of, write_survey_outputs
from ptinto_opt.errors import MovementListError
from ptinto_opt.fileio import read_text_file
from ptinto_opt.input_limits import MAX_LIST_BYTES
from ptinto_opt.movement import parse_movement_list, run_movement_list
from ptinto_opt.planners.optimiser.params import PlannerParams
from ptinto_opt.runs.export import stream_and_export
from ptinto_opt.runs.result import RunResult


def cmd_run(args: argparse.Namespace) -> int:
    loads = loads_of(args)
    check_out(args.out)
    path: Path = args.list
    text = read_text_file(path, "movement list", MovementListError, MAX_LIST_BYTES)
    commands = parse_movement_list(text, str(path))
    terrain = terrain_of(args)
    start, heading = start_xy(args, terrain), start_heading(args)

    def run(sink) -> RunResult:
        # The optimiser's paces keep their margin with the payload.
        result = run_movement_list(commands, terrain, start,
                                   params=PlannerParams(loads=loads),
                                   progress=progress(args.quiet, "movements"),
                                   start_heading=heading, sink=sink)
        end_progress(args.quiet)
        return result

    # Streamed: rows are certified and written as paces end (flat memory); on a survey
    # the blocks, map frame, GeoJSON and overview beside them, as plan writes them.
    return report_run(stream_and_export(
        run, terrain, args.out, loads,
        then=lambda stage, record: write_survey_outputs(stage, record, terrain)))


def register(sub) -> None:
    p = sub.add_parser("run", help="run a movement list (docs/movement-lists.md)")
    p.add_argument("list", metavar="LIST", type=Path,
                   help="movement list file (one command a line)")
    p.add_argument("--terrain", required=True, help=TERRAIN_HELP)
    add_import_options(p)
    add_start_and_output_options(p)
    add_heading_option(p)
    add_load_options(p)
    p.set_defaults(func=cmd_run)
