"""The ``ptinto-opt`` command line.

Every error the package raises on purpose (:class:`PtintoError`) and every bad argument
becomes one line on stderr and exit code 2; ``check`` exits 1 when an invariant breaks.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Callable, Sequence
from pathlib import Path

from .errors import PtintoError


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, exit 2
        raise PtintoError(f"{self.prog}: {message} (see --help)")


def finite_float(text: str) -> float:
    """An argparse type: a finite number (no nan, no inf)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"not a finite number: {text!r}")
    return value


def _add_run_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--terrain", required=True,
                   help="paper | flat | random:SEED | FILE.csv (block heights in integer cm)")
    p.add_argument("--paces", type=int, default=None, help="maximum number of paces")
    p.add_argument("--goal-x-m", type=finite_float, default=None,
                   help="goal: body centre x >= X [m]")
    p.add_argument("--start-x-m", type=finite_float, default=None, help="start body centre x [m]")
    p.add_argument("--start-y-m", type=finite_float, default=None, help="start body centre y [m]")
    p.add_argument("--out", required=True, type=Path, help="output directory")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")


def _start(args: argparse.Namespace, terrain) -> tuple[float, float]:
    if (args.start_x_m is None) != (args.start_y_m is None):
        raise PtintoError("give both --start-x-m and --start-y-m, or neither")
    if args.start_x_m is None:
        return terrain.start_xy
    return (args.start_x_m, args.start_y_m)


def _check_out(out: Path) -> None:
    """An output directory must be one, or not exist yet (checked before any planning)."""
    if out.exists() and not out.is_dir():
        raise PtintoError(f"--out {out}: exists and is not a directory")


def _check_paces(args: argparse.Namespace) -> None:
    """Validate what a run's arguments can say before any planning starts."""
    if args.paces is not None and args.paces < 1:
        raise PtintoError(f"--paces must be at least 1, got {args.paces}")
    _check_out(args.out)


def _progress(quiet: bool, label: str) -> Callable[[int], None] | None:
    if quiet:
        return None

    def report(pace: int) -> None:
        print(f"\r{label}: pace {pace}", end="", file=sys.stderr, flush=True)

    return report


def _print_summary(record: dict) -> None:
    print(f"{record['method']} on {record['terrain']}: {record['status']} after "
          f"{record['paces']} paces, {record['distance_m']:.3f} m, min stability margin "
          f"{record['min_stability_margin_m'] * 100:.1f} cm, {record['wall_time_s']:.2f} s")
    print(f"  {record['reason']}")


def run_baseline(args: argparse.Namespace, terrain, lift: float | None, out: Path,
                 quiet: bool) -> dict:
    from .baseline import walk_stepwise
    from .run import certify_and_export

    kwargs = {}
    if args.paces is not None:
        kwargs["max_paces"] = args.paces
    result = walk_stepwise(terrain, start_xy=_start(args, terrain), goal_x=args.goal_x_m,
                           lift=lift, progress=_progress(quiet, "baseline"), **kwargs)
    if not quiet:
        print(file=sys.stderr)
    return certify_and_export(result, terrain, out)


def cmd_baseline(args: argparse.Namespace) -> int:
    from .ground import load_terrain

    _check_paces(args)
    terrain = load_terrain(args.terrain)
    lift = None if args.lift_cm is None else args.lift_cm / 100.0
    if lift is not None and lift <= 0:
        raise PtintoError(f"--lift-cm must be positive, got {args.lift_cm}")
    record = run_baseline(args, terrain, lift, args.out, args.quiet)
    _print_summary(record)
    print(f"  wrote {' and '.join(record['files'])}")
    return 0 if record["status"] != "check_failed" else 1


def cmd_check(args: argparse.Namespace) -> int:
    from .checker import check_trajectory
    from .ground import load_terrain
    from .trajectory import read_csv

    terrain = load_terrain(args.terrain)
    traj = read_csv(args.trajectory)
    report = check_trajectory(traj, terrain)
    for problem in report.problems:
        print(problem)
    verdict = "all invariants hold" if report.ok else f"{len(report.problems)} broken"
    print(f"{args.trajectory}: {report.rows} rows, {verdict}; minimum static stability "
          f"margin {report.min_margin_m * 100:.2f} cm at row {report.margin_row}")
    return 0 if report.ok else 1


def cmd_view(args: argparse.Namespace) -> int:
    from .ground import load_terrain
    from .trajectory import read_csv
    from .viz import render_views, row_for_pace

    terrain = load_terrain(args.terrain)
    traj = read_csv(args.trajectory)
    if args.row is not None and args.pace is not None:
        raise PtintoError("give --row or --pace, not both")
    row = row_for_pace(traj, args.pace) if args.pace is not None else (
        len(traj) - 1 if args.row is None else args.row)
    out = render_views(traj, terrain, row, args.out)
    print(f"wrote {out} (row {row} of {len(traj)})")
    return 0


def cmd_animate(args: argparse.Namespace) -> int:
    from .ground import load_terrain
    from .trajectory import read_csv
    from .viz import render_animation

    if args.fps < 1 or args.max_frames < 2 or (args.every is not None and args.every < 1):
        raise PtintoError("--fps, --every must be >= 1 and --max-frames >= 2")
    terrain = load_terrain(args.terrain)
    traj = read_csv(args.trajectory)
    out = render_animation(traj, terrain, args.out, fps=args.fps, every=args.every,
                           view=args.view, max_frames=args.max_frames,
                           progress=not args.quiet)
    print(f"wrote {out}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="ptinto-opt", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    p = sub.add_parser("baseline", help="walk with the paper's stepwise method")
    _add_run_options(p)
    p.add_argument("--lift-cm", type=finite_float, default=None,
                   help="documented deviation: end the raise once every swing foot is this "
                        "high [cm] (default: the paper's literal raise to the range limits)")
    p.set_defaults(func=cmd_baseline)

    p = sub.add_parser("check", help="check a trajectory CSV against PTINTO.md section 5")
    p.add_argument("trajectory", type=Path)
    p.add_argument("--terrain", required=True)
    p.set_defaults(func=cmd_check)

    p = sub.add_parser("view", help="front, side, top and 3-D views of one state (PNG)")
    p.add_argument("trajectory", type=Path)
    p.add_argument("--terrain", required=True)
    p.add_argument("--out", required=True, type=Path, help="output PNG")
    p.add_argument("--row", type=int, default=None, help="row (step) to draw; default last")
    p.add_argument("--pace", type=int, default=None, help="draw the last row of this pace")
    p.set_defaults(func=cmd_view)

    p = sub.add_parser("animate", help="animate a whole run (GIF; mp4 with ffmpeg)")
    p.add_argument("trajectory", type=Path)
    p.add_argument("--terrain", required=True)
    p.add_argument("--out", required=True, type=Path, help="output .gif or .mp4")
    p.add_argument("--view", choices=("side", "3d"), default="side")
    p.add_argument("--fps", type=int, default=10, help="frames per second")
    p.add_argument("--every", type=int, default=None, help="draw every N-th row")
    p.add_argument("--max-frames", type=int, default=300)
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_animate)

    from . import optimiser_cli

    optimiser_cli.register(sub, "plan")
    optimiser_cli.register(sub, "compare")
    from . import movement  # ptinto-opt run LIST
    movement.register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    try:
        args = build_parser().parse_args(argv)
        return int(args.func(args))
    except PtintoError as exc:
        print(f"ptinto-opt: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:  # an output path that cannot be written, a full disk, ...
        where = f": {exc.filename}" if exc.filename else ""
        print(f"ptinto-opt: error: {exc.strerror or exc}{where}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("ptinto-opt: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
