"""``ptinto-opt animate``: a whole run as a GIF (mp4 with ffmpeg)."""

from __future__ import annotations

import argparse

from ptinto_opt.cli.options import (
    add_drawing_arguments,
    check_out_file,
    input_trajectory,
    route_beside,
)
from ptinto_opt.errors import PtintoError
from ptinto_opt.robot.trajectory import read_csv
from ptinto_opt.terrain.ground import load_terrain


def cmd_animate(args: argparse.Namespace) -> int:
    from ptinto_opt.viz import render_animation  # deferred: matplotlib

    if args.fps < 1 or args.max_frames < 2 or (args.every is not None and args.every < 1):
        raise PtintoError("--fps, --every must be >= 1 and --max-frames >= 2")
    check_out_file(args.out)
    terrain = load_terrain(args.terrain)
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
    p.add_argument("--fps", type=int, default=10, help="frames per second")
    p.add_argument("--every", type=int, default=None, help="draw every N-th row")
    p.add_argument("--max-frames", type=int, default=300)
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_animate)
