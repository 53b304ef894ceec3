"""``ptinto-opt show``: a run replayed in 3-D in one self-contained HTML page."""

from __future__ import annotations

import argparse
import time

from ptinto_opt.cli.options import (
    add_drawing_arguments,
    check_out_file,
    input_trajectory,
    integer,
    loads_beside,
)
from ptinto_opt.cli.survey import terrain_of
from ptinto_opt.errors import PtintoError
from ptinto_opt.input_limits import MAX_TRAJECTORY_ROWS


def cmd_show(args: argparse.Namespace) -> int:
    started = time.perf_counter()
    check_out_file(args.out)
    if args.out.suffix.lower() not in (".html", ".htm"):
        raise PtintoError(f"--out {args.out}: give an .html file name")
    terrain = terrain_of(args)
    from ptinto_opt.show import MAX_FRAMES, build_scene, check_on_terrain, read_show_csv, write_page

    path = input_trajectory(args.trajectory)
    traj, forces = read_show_csv(path)
    check_on_terrain(traj, terrain, str(path))
    scene = build_scene(traj, terrain, forces, max_frames=args.max_frames or MAX_FRAMES,
                        loads=loads_beside(path))  # the run's payload in the CoM
    out = write_page(scene, args.out, f"PTinto on {terrain.name}: {path.name}")
    size = out.stat().st_size / 1e6
    print(f"wrote {out} ({len(scene.rows)} frames of {len(traj)} rows, "
          f"{'with' if forces is not None else 'no'} foot forces, {size:.1f} MB, "
          f"{time.perf_counter() - started:.1f} s)")
    return 0


def register(sub) -> None:
    p = sub.add_parser("show", help="replay a run in 3-D in one self-contained HTML page")
    add_drawing_arguments(p, "output .html")
    p.add_argument("--max-frames", type=integer(2, MAX_TRAJECTORY_ROWS), default=None,
                   help="at most this many rows as animation keys, spread over the run "
                        "(the viewer interpolates between them); default 5000")
    p.set_defaults(func=cmd_show)
