"""Options shared by the commands, and what a run prints."""

from __future__ import annotations

import argparse
import math
import os
import re
import sys
from collections.abc import Callable, Sequence
from pathlib import Path

from ptinto_opt.errors import LoadError, PtintoError
from ptinto_opt.fileio import check_output_dir, recover_output_dir
from ptinto_opt.input_limits import MAX_PACES, MAX_SUMMARY_BYTES, count_digits, quote, shown
from ptinto_opt.jsonio import read_json
from ptinto_opt.navigation.goals import MAX_HEADING_DEG
from ptinto_opt.runs.export import RUN_FILES
from ptinto_opt.statics.loads import (
    DEFAULT_LOADS,
    MAX_PAYLOAD_KG,
    PAYLOAD_BOX_M,
    Loads,
    loads_from_summary,
)
from ptinto_opt.statics.start import start_pose

TERRAIN_HELP = ("paper | flat | random:SEED[:ROWSxCOLS[:AMP]] (0-20 cm, or 0-AMP cm, in "
                "5 cm steps) | step-up:H | step-down:H | bump:H | trench:H (H in cm, "
                "20 x 10 blocks, the feature at row 6; docs/terrains.md) | wall-gap[:H] "
                "| wall-corner[:H] | pillars[:H] (150 cm obstacles to walk around) | FILE.csv "
                "(block heights in integer cm, 37! without a foothold) | DIR (its terrain.csv) | "
                "a survey: GeoTIFF or raster, LAS/LAZ, PLY, x,y,z text, .npy/.npz/PNG "
                "with a JSON sidecar (docs/survey.md)")


# What a number option takes: ASCII digits only (float() and int() would also take "3_0"
# and Arabic-Indic or full-width digits).
_INTEGER = re.compile(r"[+-]?[0-9]+")
_DECIMAL = re.compile(r"[+-]?([0-9]+(\.[0-9]*)?|\.[0-9]+)([eE][+-]?[0-9]+)?")
_NON_FINITE = re.compile(r"[+-]?(inf|infinity|nan)", re.IGNORECASE)


def finite_float(text: str) -> float:
    """An argparse type: a finite decimal number in ASCII (no nan, no inf).

    Args:
        text: the option's argument.

    Returns:
        Its value.
    """
    if _NON_FINITE.fullmatch(text):
        raise argparse.ArgumentTypeError(f"not a finite number: {quote(text)}")
    if not _DECIMAL.fullmatch(text):
        raise argparse.ArgumentTypeError(f"not a number (ASCII digits): {quote(text)}")
    value = float(text)
    if not math.isfinite(value):  # 1e999
        raise argparse.ArgumentTypeError(f"not a finite number: {quote(text)}")
    return value


def integer(lo: int, hi: int) -> Callable[[str], int]:
    """An argparse type: an integer in ASCII digits from ``lo`` to ``hi``, its digits
    counted before it is converted (so 5000 digits are beyond ``hi``, not beyond Python's
    limit on ``int()``).

    Args:
        lo, hi: the smallest and largest value allowed.

    Returns:
        The type: the argument's value, or an ``ArgumentTypeError`` naming the range.
    """
    def parse(text: str) -> int:
        if not _INTEGER.fullmatch(text):
            raise argparse.ArgumentTypeError(f"not an integer (ASCII digits): {quote(text)}")
        if count_digits(text.lstrip("-")) > len(str(max(abs(lo), abs(hi)))):
            value = None
        else:
            value = int(text)
        if value is None or not lo <= value <= hi:
            raise argparse.ArgumentTypeError(f"must be from {lo} to {hi}, got {quote(text)}")
        return value

    parse.__name__ = "integer"
    return parse


def local_point(text: str) -> tuple[float, float, float]:
    """An argparse type: X,Y,Z, three finite numbers [m]."""
    parts = text.split(",")
    if len(parts) != 3:
        raise argparse.ArgumentTypeError(f"give X,Y,Z (three numbers), not {quote(text)}")
    x, y, z = (finite_float(v) for v in parts)
    return x, y, z


def _pair(text: str) -> tuple[float, float]:
    parts = text.split(",")
    if len(parts) != 2:
        raise argparse.ArgumentTypeError(f"give E,N (two numbers [m]), not {text[:40]!r}")
    return finite_float(parts[0]), finite_float(parts[1])


def _box(text: str) -> tuple[float, float, float, float]:
    parts = text.split(",")
    if len(parts) != 4:
        raise argparse.ArgumentTypeError(f"give E0,N0,E1,N1 (four numbers [m]), not "
                                         f"{text[:40]!r}")
    e0, n0, e1, n1 = (finite_float(v) for v in parts)
    return e0, n0, e1, n1


def add_import_options(p: argparse.ArgumentParser) -> None:
    """How a survey source becomes blocks (``--origin-map`` ... ``--datum-m``)."""
    p.add_argument("--origin-map", type=_pair, default=None, metavar="E,N",
                   help="survey: map corner of block (0, 0) [m], snapped down to 50 cm "
                        "(default: the data's lower-left corner)")
    p.add_argument("--region-map", type=_box, default=None, metavar="E0,N0,E1,N1",
                   help="survey: the part of the data to import [m]")
    p.add_argument("--max-roughness-cm", type=finite_float, default=10.0,
                   help="survey: a block whose samples span more holds no foothold "
                        "(default 10)")
    p.add_argument("--min-valid-fraction", type=finite_float, default=0.5,
                   help="survey: a block with less of its area holding data holds no "
                        "foothold (default 0.5)")
    p.add_argument("--datum-m", type=finite_float, default=None, metavar="Z",
                   help="survey: map height of the blocks' zero [m] (default: the lowest "
                        "block)")


def survey_options(args: argparse.Namespace):
    """The :class:`~ptinto_opt.terrain.survey.SurveyOptions` of the options."""
    from ptinto_opt.terrain.survey import SurveyOptions  # deferred: the survey extra

    return SurveyOptions(origin_map=getattr(args, "origin_map", None),
                         region_map=getattr(args, "region_map", None),
                         max_roughness=getattr(args, "max_roughness_cm", 10.0) / 100.0,
                         min_valid_fraction=getattr(args, "min_valid_fraction", 0.5),
                         datum_m=getattr(args, "datum_m", None))


def add_load_options(p: argparse.ArgumentParser, defaults: bool = True) -> None:
    """``--payload-kg``, ``--payload-at-m`` and ``--mu`` (PTINTO.md section 8);
    ``defaults``: None when not given (``check`` then reads them beside the file)."""
    beside = "" if defaults else "the summary.json beside the file, else "
    p.add_argument("--payload-kg", type=finite_float, default=0.0 if defaults else None,
                   help=f"payload mass [kg], 0 to {MAX_PAYLOAD_KG:g} (default {beside}0)")
    p.add_argument("--payload-at-m", type=local_point, default=None, metavar="X,Y,Z",
                   help=f"payload position in the body frame [m], each within "
                        f"+-{PAYLOAD_BOX_M:g} (default {beside}the body centre 0,0,0)")
    p.add_argument("--mu", type=finite_float, default=0.5 if defaults else None,
                   help=f"friction coefficient of the ground (default {beside}0.5)")


def loads_of(args: argparse.Namespace, found: Loads | None = None) -> Loads:
    """The loads the options give, checked (one error line for a bad value): each of
    ``--payload-kg``, ``--payload-at-m`` and ``--mu`` where given, else ``found``'s value
    (``check``: the summary's), else the default."""
    base = DEFAULT_LOADS if found is None else found

    def given(name: str, default):
        value = getattr(args, name)
        return default if value is None else value

    return Loads.of(payload_kg=given("payload_kg", base.payload_kg),
                    payload_at=given("payload_at_m", base.payload_at),
                    mu=given("mu", base.mu))


def beside(path: Path) -> dict | None:
    """The summary.json beside a trajectory file, or None where there is none."""
    where = path.parent / "summary.json"
    if not where.is_file():
        return None
    record = read_json(where, "summary", LoadError, MAX_SUMMARY_BYTES)
    return record if isinstance(record, dict) else None


def route_beside(path: Path):
    """The route of the summary.json beside a trajectory file (its ``route`` field, a list
    of [x, y] pairs [m]) as an (n, 2) array, or None where there is none; a bad one is a
    one-line error. Imports the drawing package (matplotlib): for drawing commands."""
    record = beside(path)
    if record is None or record.get("route") is None:
        return None
    from ptinto_opt.viz.paths import as_route  # deferred: matplotlib

    return as_route(record["route"], f"{path.parent / 'summary.json'}: route")


def loads_beside(path: Path) -> Loads | None:
    """The loads the summary.json beside a trajectory file names (its payload), or None."""
    record = beside(path)
    return None if record is None else loads_from_summary(
        record, source=str(path.parent / "summary.json"))


def add_start_and_output_options(p: argparse.ArgumentParser) -> None:
    """``--start-x-m``, ``--start-y-m``, ``--out`` and ``--quiet``."""
    p.add_argument("--start-x-m", type=finite_float, default=None, help="start body centre x [m]")
    p.add_argument("--start-y-m", type=finite_float, default=None, help="start body centre y [m]")
    p.add_argument("--start-map", type=_pair, default=None, metavar="E,N",
                   help="survey: start body centre in map coordinates [m]")
    p.add_argument("--goal-map", type=_pair, default=None, metavar="E,N",
                   help="survey: goal in map coordinates [m] (a point goal where the "
                        "command takes one, else the line through it)")
    p.add_argument("--out", required=True, type=Path, help="output directory")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")


def add_run_options(p: argparse.ArgumentParser) -> None:
    """The options of a planning run: terrain, paces, goal, start, output."""
    p.add_argument("--terrain", required=True, help=TERRAIN_HELP)
    add_import_options(p)
    p.add_argument("--paces", type=integer(1, MAX_PACES), default=None,
                   help=f"maximum number of paces (1 to {MAX_PACES})")
    p.add_argument("--goal-x-m", type=finite_float, default=None,
                   help="goal: body centre x >= X [m]")
    add_start_and_output_options(p)
    add_load_options(p)


def add_heading_option(p: argparse.ArgumentParser) -> None:
    """``--start-heading-deg``: the rest pose turned about the vertical (PTINTO.md 7)."""
    p.add_argument("--start-heading-deg", type=finite_float, default=0.0,
                   help="start heading [deg], counter-clockwise from +x (default 0)")


def add_goal_options(p: argparse.ArgumentParser) -> None:
    """The point goal and heading options of PTINTO.md section 7 (``--goal-x-m`` is a
    run option), and ``--start-heading-deg``."""
    p.add_argument("--goal-y-m", type=finite_float, default=None,
                   help="with --goal-x-m: a point goal (X, Y) [m] instead of the line x >= X")
    p.add_argument("--goal-radius-m", type=finite_float, default=None,
                   help="a point goal's radius [m] (default 0.25)")
    p.add_argument("--goal-heading-deg", type=finite_float, default=None,
                   help="a point goal's heading [deg], reached within 5 deg")
    add_heading_option(p)


def goal_of(args: argparse.Namespace, terrain, start: tuple[float, float]):
    """The run's goal (:class:`~ptinto_opt.navigation.goals.Goal`) from the options, checked."""
    from ptinto_opt.navigation.goals import make_goal

    return make_goal(terrain, start, getattr(args, "goal_x_m", None),
                     getattr(args, "goal_y_m", None), getattr(args, "goal_radius_m", None),
                     getattr(args, "goal_heading_deg", None))


def start_heading(args: argparse.Namespace) -> float:
    """The start heading [rad] from ``--start-heading-deg`` (0 where a command has none)."""
    deg = getattr(args, "start_heading_deg", 0.0)
    if abs(deg) > MAX_HEADING_DEG:
        raise PtintoError(f"--start-heading-deg must be within +-{MAX_HEADING_DEG:g}, got "
                          f"{shown(deg)}")
    return math.radians(deg)


def start_xy(args: argparse.Namespace, terrain) -> tuple[float, float]:
    """The start from ``--start-x-m``/``--start-y-m``, or the terrain's default; checked
    with the run's goal (``--goal-x-m``, where the command has it) as the planners will,
    so that a bad one is refused before the optimiser is prepared."""
    if (args.start_x_m is None) != (args.start_y_m is None):
        raise PtintoError("give both --start-x-m and --start-y-m, or neither")
    start = terrain.start_xy if args.start_x_m is None else (args.start_x_m, args.start_y_m)
    if hasattr(args, "goal_x_m"):
        goal_of(args, terrain, start)
    start_pose(terrain, start, heading=start_heading(args))
    return start


def check_out(out: Path, names: Sequence[str] = RUN_FILES) -> None:
    """An output directory must be new, empty or an earlier output set holding only
    ``names``: it is replaced as a whole (checked before any planning)."""
    if out.exists() and not out.is_dir():
        raise PtintoError(f"--out {out}: exists and is not a directory")
    recover_output_dir(out)
    check_output_dir(out, names)


def add_drawing_arguments(p: argparse.ArgumentParser, out_help: str) -> None:
    """The trajectory file, ``--terrain`` and ``--out`` (a file) of a drawing command."""
    p.add_argument("trajectory", type=Path)
    p.add_argument("--terrain", required=True, help=TERRAIN_HELP)
    add_import_options(p)
    p.add_argument("--out", required=True, type=Path, help=out_help)


def check_out_file(out: Path) -> None:
    """An output file must not be a directory (checked before any drawing)."""
    if out.is_dir():
        raise PtintoError(f"--out {out}: is a directory, give a file name")


def input_trajectory(path: Path) -> Path:
    """``path``, with its output directory put back where a killed swap left it missing."""
    if not path.exists():
        missing = [d for d in Path(os.path.abspath(path)).parents if not d.exists()]
        for directory in reversed(missing):  # the outermost first: it holds the others
            recover_output_dir(directory)
    return path


def check_paces(args: argparse.Namespace, names: Sequence[str] = RUN_FILES) -> Loads:
    """Validate what a run's arguments can say before any planning starts (``--paces``
    is checked as it is parsed); the loads."""
    loads = loads_of(args)
    check_out(args.out, names)
    return loads


def progress(quiet: bool, label: str) -> Callable[[int], None] | None:
    """A progress callback printing the pace on stderr, or None when ``quiet``."""
    if quiet:
        return None

    def report(pace: int) -> None:
        print(f"\r{label}: pace {pace}", end="", file=sys.stderr, flush=True)

    return report


def end_progress(quiet: bool) -> None:
    """End the progress line on stderr."""
    if not quiet:
        print(file=sys.stderr)


def print_summary(record: dict) -> None:
    """Two lines: the outcome of a run and its reason."""
    print(f"{record['method']} on {record['terrain']}: {record['status']} after "
          f"{record['paces']} paces, {record['distance_m']:.3f} m, min stability margin "
          f"{record['min_stability_margin_m'] * 100:.1f} cm, {record['wall_time_s']:.2f} s")
    print(f"  {record['reason']}")


def report_run(record: dict) -> int:
    """Print a run's summary and files; the exit code (1 when the checker refused it)."""
    print_summary(record)
    print(f"  wrote {' and '.join(record['files'])}")
    return 0 if record["status"] != "check_failed" else 1
