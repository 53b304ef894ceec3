"""The ground: a grid of 50 cm blocks with integer heights in cm (PTINTO.md section 3).

The grid itself (:class:`Terrain`, :func:`block_index`, :func:`flat_top`) is
:mod:`ptinto_opt.terrain.grid`; this module reads, writes and names terrains.

Terrain specifications understood by :func:`load_terrain`:

- ``paper``: the paper's ground (4 rows of zeros, the 6 published rows, 4 rows of zeros);
  start above (1.0 m, 2.5 m), goal x >= 6.0 m.
- ``flat``: the same 14 x 10 grid, all zeros, same start and goal.
- ``random:SEED`` (optionally ``random:SEED:ROWSxCOLS``, ``random:SEED:ROWSxCOLS:AMP``): a
  seeded random terrain, heights 0-20 cm (0-AMP cm) in 5 cm steps, the first 4 rows flat
  (zero) as the start area.
- ``step-up:H``, ``step-down:H``, ``bump:H``, ``trench:H``: the obstacle families of
  :mod:`ptinto_opt.terrain.families`, each named by its spec.
- ``wall-gap[:H]``, ``wall-corner[:H]``, ``pillars[:H]``: the navigation terrains of
  :mod:`ptinto_opt.terrain.families` (obstacles 150 cm tall unless H is given).
- any other string: a CSV file (no header, one line per block row, integer cm; a block
  written with a trailing ``!``, ``37!``, holds no foothold, PTINTO.md section 9).

A file or random terrain starts at x = 1.0 m and the middle of its width, with the goal
1.0 m before its far end. Their sizes and heights are bounded by :mod:`ptinto_opt.input_limits`.
"""

from __future__ import annotations

import csv
import math
import re
from pathlib import Path

import numpy as np

from ptinto_opt.errors import GoalError, PtintoError, StartError, TerrainError
from ptinto_opt.fileio import read_text_file
from ptinto_opt.input_limits import (
    MAX_COORD_M,
    MAX_HEIGHT_CM,
    MAX_TERRAIN_BLOCKS,
    MAX_TERRAIN_FILE_BYTES,
    MAX_TERRAIN_SIDE,
    quote,
)
from ptinto_opt.robot.frames import rot_z, to_world
from ptinto_opt.robot.geometry import PTINTO, RobotGeometry, feet_local, rest_angles
from ptinto_opt.terrain.families import (
    RANDOM_AMP_CM,
    parse_family,
    parse_random,
    random_heights,
)
from ptinto_opt.terrain.georef import is_survey_source, read_terrain_json
from ptinto_opt.terrain.grid import (  # noqa: F401 (the grid's names, as before)
    BLOCK,
    EDGE_DECIMALS,
    FLAT_WINDOW,
    MapFrame,
    Terrain,
    block_index,
    flat_top,
    terrain_csv_text,
)

START_ROWS = 4  # rows of the flat start area in built-in and random terrains
_INTEGER = re.compile(r"[+-]?[0-9]+")

PAPER_ROWS = (
    (5, 5, 0, 0, 0, 0, 0, 0, 0, 0),
    (5, 10, 5, 0, 0, 0, 5, 5, 5, 5),
    (10, 10, 10, 5, 5, 5, 5, 5, 5, 5),
    (20, 20, 10, 10, 10, 10, 10, 10, 5, 5),
    (10, 20, 20, 20, 10, 10, 10, 20, 10, 5),
    (10, 10, 10, 10, 10, 20, 20, 20, 10, 5),
)


def paper_terrain() -> Terrain:
    rows = [(0,) * 10] * START_ROWS + list(PAPER_ROWS) + [(0,) * 10] * 4
    return Terrain(np.array(rows, dtype=int), "paper", (1.0, 2.5), 6.0)


def flat_terrain() -> Terrain:
    return Terrain(np.zeros((14, 10), dtype=int), "flat", (1.0, 2.5), 6.0)


def random_terrain(seed: int, rows: int = 14, cols: int = 10,
                   amp_cm: int | None = None) -> Terrain:
    """Heights drawn uniformly from {0, 5, ..., amp_cm} cm (None: 0-20 cm, named as
    before); the first 4 rows flat (0)."""
    name = f"random:{seed}" + ("" if (rows, cols) == (14, 10) else f":{rows}x{cols}")
    if amp_cm is not None:
        name = f"random:{seed}:{rows}x{cols}:{amp_cm}"
    check_size(rows, cols, name)
    h = random_heights(seed, rows, cols, RANDOM_AMP_CM if amp_cm is None else amp_cm,
                       START_ROWS)
    return _with_default_start(h, name)


def _with_default_start(h: np.ndarray, name: str) -> Terrain:
    rows, cols = h.shape
    return Terrain(h.astype(int), name, (1.0, cols * BLOCK / 2), rows * BLOCK - 1.0)


def check_size(rows: int, cols: int, name: str) -> None:
    """TerrainError unless a grid of rows x cols blocks is within the limits."""
    if not (1 <= rows <= MAX_TERRAIN_SIDE and 1 <= cols <= MAX_TERRAIN_SIDE):
        raise TerrainError(f"{name}: {rows} x {cols} blocks: rows and columns must be "
                           f"1 to {MAX_TERRAIN_SIDE} (100 km)")
    if rows * cols > MAX_TERRAIN_BLOCKS:
        raise TerrainError(f"{name}: {rows} x {cols} blocks is more than the limit of "
                           f"{MAX_TERRAIN_BLOCKS} blocks")


def _height(cell: str, path: Path, r: int, c: int) -> int:
    """The height [cm] in row r, column c (ASCII digits, within the limit), or
    TerrainError."""
    where = f"{path}: row {r}, column {c}"
    if not _INTEGER.fullmatch(cell):  # int() would also take "1_0" and "١٠"
        kind = "NaN" if cell.lower() in ("nan", "+nan", "-nan") else "non-integer"
        raise TerrainError(f"{where}: {kind} height {quote(cell)} "
                           "(heights are non-negative integers in cm)")
    negative, digits = cell.startswith("-"), cell.lstrip("+-")
    value = digits.lstrip("0") or "0"
    if negative and value != "0":
        raise TerrainError(f"{where}: negative height {quote(cell)} cm")
    # Counted before int(), which refuses more than 4300 digits.
    if len(value) > len(str(MAX_HEIGHT_CM)) or int(value) > MAX_HEIGHT_CM:
        raise TerrainError(f"{where}: height {quote(value)} cm is beyond the limit of "
                           f"{MAX_HEIGHT_CM} cm")
    return int(value)


def _cell(cell: str, path: Path, r: int, c: int, marks: list[tuple[int, int]]) -> int:
    """The height [cm] of a cell that is not plain digits: ``37!`` (a no-foothold block,
    recorded in ``marks`` as its 0-based (row, column)) or the full check of
    :func:`_height`."""
    cell = cell.strip()
    if cell.endswith("!"):
        marks.append((r - 1, c - 1))
        cell = cell[:-1]
    return _height(cell, path, r, c)


def read_terrain_csv(path: str | Path) -> Terrain:
    """Read a terrain CSV (no header, integer cm, ``37!`` for a block without a foothold);
    errors name file, row and column. A ``terrain.json`` beside the file makes it a survey
    (PTINTO.md section 9: no ground outside it, no default start or goal).

    The file, its size and its heights are bounded by :mod:`ptinto_opt.input_limits`."""
    path = Path(path)
    text = read_text_file(path, "terrain file", TerrainError, MAX_TERRAIN_FILE_BYTES)
    rows: list[list[int]] = []
    marks: list[tuple[int, int]] = []
    lines = text.splitlines()
    while lines and not lines[-1].strip():  # trailing blank lines, as editors leave them
        lines.pop()
    for r, line in enumerate(csv.reader(lines), start=1):
        if not line or all(not c.strip() for c in line):
            raise TerrainError(f"{path}: row {r}: empty row")
        check_size(r, len(line), f"{path}: row {r}")
        values = [int(cell) if cell.isascii() and cell.isdigit() and len(cell) < 5
                  else _cell(cell, path, r, c, marks)  # else the full check
                  for c, cell in enumerate(line, start=1)]
        if rows and len(values) != len(rows[0]):
            raise TerrainError(f"{path}: row {r}: {len(values)} columns, expected "
                               f"{len(rows[0])} like row 1 (ragged rows)")
        rows.append(values)
    if not rows:
        raise TerrainError(f"{path}: empty terrain file")
    heights = np.array(rows, dtype=int)
    mask = None
    if marks:
        mask = np.zeros(heights.shape, dtype=bool)
        mask[tuple(np.array(marks).T)] = True
    sidecar = path.with_name("terrain.json")
    if sidecar.is_file():
        return Terrain(heights, str(path), None, math.nan, mask, False,
                       read_terrain_json(sidecar))
    terrain = _with_default_start(heights, str(path))
    return terrain if mask is None else Terrain(heights, str(path), terrain.start_xy,
                                                terrain.goal_x, mask)


def load_terrain(spec: str) -> Terrain:
    """A terrain from a specification (see the module docstring); a survey source (a
    raster, point cloud or array, :mod:`ptinto_opt.terrain.survey`) is imported with the
    default options, and a directory holding ``terrain.csv`` is read as that file."""
    if spec == "paper":
        return paper_terrain()
    if spec == "flat":
        return flat_terrain()
    if spec.startswith("random:"):
        r = parse_random(spec)
        check_size(r.rows, r.cols, spec)
        return random_terrain(r.seed, r.rows, r.cols, r.amp_cm)
    if (family := parse_family(spec)) is not None:
        return Terrain(family.heights_cm, family.name, family.start_xy, family.goal_x,
                       goal_y=family.goal_y)
    if Path(spec).is_dir() and (Path(spec) / "terrain.csv").is_file():
        return read_terrain_csv(Path(spec) / "terrain.csv")
    if is_survey_source(spec):
        from ptinto_opt.terrain.survey import import_survey  # deferred: rasterio, laspy

        return import_survey(spec).terrain
    return read_terrain_csv(spec)


def rest_feet_world(start_xy: tuple[float, float], floor_z: float,
                    geo: RobotGeometry = PTINTO, heading: float = 0.0) -> np.ndarray:
    """World feet of the rest pose with the body centre above ``start_xy`` [m], turned to
    ``heading`` [rad] (B = Rz(heading), PTINTO.md section 7), (6, 3)."""
    body = np.array([start_xy[0], start_xy[1], floor_z + geo.body_height])
    return to_world(body, rot_z(heading), feet_local(rest_angles(geo), geo))


def check_start(terrain: Terrain, start_xy: tuple[float, float],
                geo: RobotGeometry = PTINTO, heading: float = 0.0) -> float:
    """The floor height under the rest footprints (turned to ``heading`` [rad]), or
    StartError when they differ or the start is beyond the coordinate limit [m]."""
    check_coordinates(start_xy, "start", StartError)
    feet = rest_feet_world(start_xy, 0.0, geo, heading)
    check_footholds(terrain, feet, f"start ({start_xy[0]:g} m, {start_xy[1]:g} m)",
                    StartError)
    floors = terrain.floor(feet)
    if np.ptp(floors) > 1e-12:
        heights = ", ".join(f"{100 * z:g}" for z in floors)
        raise StartError(
            f"{terrain.name}: start ({start_xy[0]:g} m, {start_xy[1]:g} m) is not flat: "
            f"the rest footprints of legs 1-6 stand on heights {heights} cm; the robot "
            "starts in the rest pose, so all six must be equal")
    return float(floors[0])


def check_footholds(terrain: Terrain, feet: np.ndarray, what: str,
                    error: type[PtintoError]) -> None:
    """``error`` when a footprint of ``feet`` ((6, 2) or (6, 3) world [m], legs 1-6) lies
    outside a survey or on a block without a foothold (PTINTO.md section 9)."""
    if not terrain.restricted:
        return
    off = terrain.off_foothold(feet)
    if off.any():
        legs = ", ".join(str(j + 1) for j in np.flatnonzero(off))
        rows, cols = terrain.heights_cm.shape
        inside = np.all((feet[:, :2] >= 0) & (feet[:, :2] < BLOCK * np.array([rows, cols])))
        where = ("on blocks without a foothold" if inside or terrain.outside_is_ground
                 else "outside the survey (there is no ground outside it)")
        raise error(f"{terrain.name}: {what}: the rest footprints of legs {legs} fall "
                    f"{where}")


def check_coordinates(xy, what: str, error: type[PtintoError]) -> tuple[float, float]:
    """``xy`` as floats, or ``error`` unless both are finite and within +-100 km
    (PTINTO.md section 3: float precision stays far below 0.1 mm there); a survey has
    no default, so None is ``error`` too."""
    if xy is None:
        raise error(f"no {what} given: a survey has no default {what}; give one in map "
                    f"coordinates (--{what}-map E,N)")
    x, y = (float(v) for v in xy)
    if not all(math.isfinite(v) and abs(v) <= MAX_COORD_M for v in (x, y)):
        raise error(f"{what} ({x:g} m, {y:g} m) is beyond the coordinate limit: x and y "
                    f"must lie within +-{MAX_COORD_M:g} m")
    return x, y


def line_goal(terrain: Terrain, start_xy: tuple[float, float],
              goal_x: float | None = None) -> float:
    """The line goal [m] of a run from ``start_xy``: ``goal_x``, or for None the
    terrain's default; GoalError unless it lies ahead of the start (PTINTO.md section 7)
    and within the coordinate limit. The planners call it before anything else."""
    x = check_coordinates(start_xy, "start", StartError)[0]
    if goal_x is None:
        if not math.isfinite(terrain.goal_x):
            raise GoalError(f"{terrain.name}: no goal given: a survey has no default goal; "
                            "give one in map coordinates (--goal-map E,N)")
        if terrain.goal_x > x:
            return terrain.goal_x
        rows = terrain.heights_cm.shape[0]
        short = (f" (the terrain is too short: {rows} row{'s' * (rows != 1)} of 50 cm)"
                 if tuple(start_xy) == tuple(terrain.start_xy) else "")
        raise GoalError(f"{terrain.name}: the default goal x >= {terrain.goal_x:.3f} m is "
                        f"not ahead of the start x = {x:.3f} m{short}; give a goal ahead "
                        "of the start")
    goal_x = float(goal_x)
    if not (math.isfinite(goal_x) and abs(goal_x) <= MAX_COORD_M):
        raise GoalError(f"goal x >= {goal_x:g} m is beyond the coordinate limit of "
                        f"+-{MAX_COORD_M:g} m")
    if goal_x <= x:
        raise GoalError(f"goal x >= {goal_x:.3f} m is not ahead of the start x = {x:.3f} m "
                        "(a line goal must lie ahead of the start)")
    return goal_x
