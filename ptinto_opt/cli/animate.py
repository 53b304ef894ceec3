"""``ptinto-opt animate``: a whole run as a GIF (mp4 with ffmpeg)."""

from __future__ import annotations

import argparse

from ptinto_opt.cli.options import (
    add_drawing_arguments,
    check_out_file,
    input_trajectory,
    integer,
    route_beside,
)
from ptinto_opt.cli.survey import terrain_of
from ptinto_opt.input_limits import MAX_TRAJECTORY_ROWS
from ptinto_opt.robot.trajectory import read_csv

MAX_FPS = 1000  # frames per second of an animation


def cmd_animate(args: argparse.Namespace) -> int:
    from ptinto_opt.viz import render_animation  # deferred: matplotlib

    check_out_file(args.out)
    terrain = terrain_of(args)
    traj = read_csv(input_trajectory(args.trajectory))
    out = render_animation(traj, terrain, args.out, fps=args.fps, every=args.every,
                           view=args.view, max_frames=args.max_frames,
                           progress=not args.quiet, route=route_beside(args.trajectory))
    print(f"wrote {out}")
    return 0


def register(sub) -> None:
    p = sub.add_parser("animate", help="animate a whole run (GIF; mp4 with ffmpeg)")
    add_drawing_arguments(p, "output .gif or .mp4")
    p.add_argument("--view", choices=("side", "3d", "top"), default="side",
                   help="side (X-Z), 3d, or top (X-Y, 6 m x 6 m following the body, with "
                        "the route of the summary.json beside the file where it has one)")
    p.add_argument("--fps", type=integer(1, MAX_FPS), default=10,
                   help=f"frames per second (1 to {MAX_FPS})")
    p.add_argument("--every", type=integer(1, MAX_TRAJECTORY_ROWS), default=None,
                   help="draw every N-th row")
    p.add_argument("--max-frames", type=integer(2, MAX_TRAJECTORY_ROWS), default=300)
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_animate)
