"""``ptinto-opt view``: front, side, top and 3-D views of one state (PNG)."""

from __future__ import annotations

import argparse

from ptinto_opt.cli.options import (
    add_drawing_arguments,
    check_out_file,
    input_trajectory,
    integer,
    loads_beside,
    route_beside,
)
from ptinto_opt.cli.survey import terrain_of
from ptinto_opt.errors import PtintoError
from ptinto_opt.input_limits import MAX_PACES, MAX_TRAJECTORY_ROWS
from ptinto_opt.robot.trajectory import read_csv


def cmd_view(args: argparse.Namespace) -> int:
    from ptinto_opt.viz import render_views, row_for_pace  # deferred: matplotlib

    check_out_file(args.out)
    terrain = terrain_of(args)
    traj = read_csv(input_trajectory(args.trajectory))
    if args.row is not None and args.pace is not None:
        raise PtintoError("give --row or --pace, not both")
    row = row_for_pace(traj, args.pace) if args.pace is not None else (
        len(traj) - 1 if args.row is None else args.row)
    # The payload of the run, from the summary.json beside the file, in the CoM and margin;
    # the planner's route, from the same file, on the top view.
    out = render_views(traj, terrain, row, args.out, loads_beside(args.trajectory),
                       route=route_beside(args.trajectory))
    print(f"wrote {out} (row {row} of {len(traj)})")
    return 0


def register(sub) -> None:
    p = sub.add_parser("view", help="front, side, top and 3-D views of one state (PNG)")
    add_drawing_arguments(p, "output PNG")
    # --row from 0: the viewer would count -1 from the end.
    p.add_argument("--row", type=integer(0, MAX_TRAJECTORY_ROWS - 1), default=None,
                   help="row (step) to draw, from 0; default last")
    p.add_argument("--pace", type=integer(1, MAX_PACES), default=None,
                   help="draw the last row of this pace")
    p.set_defaults(func=cmd_view)
