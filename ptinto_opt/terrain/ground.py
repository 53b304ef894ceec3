"""The ground: a grid of 50 cm blocks with integer heights in cm (PTINTO.md section 3).

Entry (i, j) of the grid (0-based) is the block covering x in [0.5 i, 0.5 i + 0.5) m and
y in [0.5 j, 0.5 j + 0.5) m; outside the grid the floor is the plane Z = 0.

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
- any other string: a CSV file (no header, one line per block row, integer cm).

A file or random terrain starts at x = 1.0 m and the middle of its width, with the goal
1.0 m before its far end. Their sizes and heights are bounded by :mod:`ptinto_opt.input_limits`.
"""

from __future__ import annotations

import csv
import math
import re
from dataclasses import dataclass
from functools import cached_property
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

BLOCK = 0.5  # [m] block side
EDGE_DECIMALS = 9  # coordinates / BLOCK are rounded to this many decimals before flooring
_SCALE = 10.0 ** EDGE_DECIMALS


def block_index(coord):
    """Index of the block holding ``coord`` [m] along one axis (x in [0.5 i, 0.5 i + 0.5)).

    ``coord / BLOCK`` is rounded to :data:`EDGE_DECIMALS` decimals first, so a point on a
    block edge up to float noise (say 1.9799999999999311 + 0.02) counts as on the edge, and
    belongs to the block that starts there, as it does once written to a CSV and read back.
    """
    if isinstance(coord, float) and math.isfinite(scaled := coord / BLOCK * _SCALE):
        # One number (the planner asks for thousands): numpy's rounding in plain floats,
        # x * 10^d rounded half to even, then divided, for the same result.
        return math.floor(round(scaled) / _SCALE)
    return np.floor((np.asarray(coord, dtype=float) / BLOCK).round(EDGE_DECIMALS)).astype(int)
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


@dataclass(frozen=True)
class Terrain:
    """A block terrain with its default start and goal.

    Attributes:
        heights_cm: block heights [cm], integer array of shape (rows along x, cols along y).
        name: how the user named it (``paper``, ``flat``, ``random:7`` or a path).
        start_xy: default start of the body centre [m].
        goal_x: default goal: the body centre's x at least this [m].
        goal_y: with it, the default goal is the point (goal_x, goal_y) instead [m].
    """

    heights_cm: np.ndarray
    name: str
    start_xy: tuple[float, float]
    goal_x: float
    goal_y: float | None = None

    @cached_property
    def heights(self) -> np.ndarray:
        """Block heights [m], shape (rows, cols)."""
        return self.heights_cm.astype(float) * 0.01

    @cached_property
    def _padded(self) -> np.ndarray:
        """Heights [m] with a ring of zeros around them: outside the grid Z = 0."""
        rows, cols = self.heights_cm.shape
        padded = np.zeros((rows + 2, cols + 2))
        padded[1:-1, 1:-1] = self.heights
        return padded

    def _cells(self, x, y) -> tuple[np.ndarray, np.ndarray]:
        """Indices into :attr:`_padded` of the blocks holding x and y (beyond the grid,
        its ring of zeros)."""
        rows, cols = self.heights_cm.shape
        return (np.minimum(np.maximum(block_index(x) + 1, 0), rows + 1),
                np.minimum(np.maximum(block_index(y) + 1, 0), cols + 1))

    def height_at(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Ground height at points (x, y) [m]; 0 outside the grid."""
        i, j = self._cells(x, y)
        return self._padded[i, j]

    def floor(self, foot_xy: np.ndarray, half_width: float = PTINTO.foot_half_width
              ) -> np.ndarray:
        """Floor(F): the highest ground under the four footprint corners [m].

        Args:
            foot_xy: foot centres, shape (..., 2) or (..., 3) (z ignored) [m].
        """
        foot_xy = np.asarray(foot_xy, dtype=float)
        x, y = foot_xy[..., 0], foot_xy[..., 1]
        # The four corners (x -/+ w, y -/+ w) share two x and two y coordinates: each is
        # put in its block once, then the 2 x 2 corners are read together.
        side = np.array([-half_width, half_width]).reshape((2,) + (1,) * x.ndim)
        i, j = self._cells(x + side, y + side)  # (2, ...) each
        return self._padded[i[:, None], j[None, :]].max(axis=(0, 1))

    def max_height_in(self, x0: float, x1: float, y0: float, y1: float) -> float:
        """Highest ground [m] over the closed rectangle [x0, x1] x [y0, y1]."""
        rows, cols = self.heights_cm.shape
        i0, i1 = int(block_index(x0)), int(block_index(x1))
        j0, j1 = int(block_index(y0)), int(block_index(y1))
        best = 0.0 if (i0 < 0 or j0 < 0 or i1 >= rows or j1 >= cols) else -np.inf
        ii0, ii1 = max(i0, 0), min(i1, rows - 1)
        jj0, jj1 = max(j0, 0), min(j1, cols - 1)
        if ii0 <= ii1 and jj0 <= jj1:
            best = max(best, float(self.heights[ii0:ii1 + 1, jj0:jj1 + 1].max()))
        return float(best)

    def block_bounds(self, i: int, j: int) -> tuple[float, float, float, float, float]:
        """(x0, x1, y0, y1, top) of block (i, j) [m]; outside the grid, top 0."""
        rows, cols = self.heights_cm.shape
        top = float(self.heights[i, j]) if (0 <= i < rows and 0 <= j < cols) else 0.0
        return i * BLOCK, (i + 1) * BLOCK, j * BLOCK, (j + 1) * BLOCK, top


def flat_top(terrain: Terrain, i: int, j: int) -> tuple[float, float, float, float, float]:
    """(x0, x1, y0, y1, top) [m] of the flat rectangle of equal-height blocks around (i, j).

    Adjacent blocks of the same height form one flat top (their shared side is no edge a
    foot can slip off), so a landing keeps its margin from real edges only. The run is
    grown along x in column j, then along y while the whole x-run keeps that height;
    outside the grid the floor is Z = 0, so a zero-height run that leaves the grid is
    unbounded on that side. The rectangle is cut to the 2 km window of :func:`_window`
    around the block: far beyond a leg's reach, anywhere within the +-100 km.
    """
    rows, cols = terrain.heights_cm.shape
    wx, wy = _window(i), _window(j)
    # Beyond the ring of zeros around the grid every block is floor alike: a block
    # further out has the flat top of the ring block in its row or column.
    i, j = min(max(i, -1), rows), min(max(j, -1), cols)
    lo_i, hi_i, lo_j, hi_j, top = _flat_run(terrain._padded, i + 1, j + 1)
    lo_i, hi_i, lo_j, hi_j = lo_i - 1, hi_i - 1, lo_j - 1, hi_j - 1
    x0 = wx[0] if lo_i < 0 else max(lo_i * BLOCK, wx[0])
    x1 = wx[1] if hi_i >= rows else min((hi_i + 1) * BLOCK, wx[1])
    y0 = wy[0] if lo_j < 0 else max(lo_j * BLOCK, wy[0])
    y1 = wy[1] if hi_j >= cols else min((hi_j + 1) * BLOCK, wy[1])
    return x0, x1, y0, y1, top


FLAT_WINDOW = 1e3  # [m] half the side of a flat top's window


def _window(k: int) -> tuple[float, float]:
    """The window [c - 1 km, c + 1 km] of block k along one axis, c the whole km nearest
    the block's centre: the block lies at least 500 m inside it, and the optimiser's
    slacks to the window's sides are of one size everywhere (a fixed bound lies behind a
    distant start; one 1e5 m off would dominate the interior-point method's barrier
    parameter). Within 500 m of the origin it is [-1 km, 1 km], the plans' old bound."""
    c = FLAT_WINDOW * math.floor((k + 0.5) * BLOCK / FLAT_WINDOW + 0.5)
    return c - FLAT_WINDOW, c + FLAT_WINDOW


def _run(mask: np.ndarray, k: int) -> tuple[int, int]:
    """The run of True in ``mask`` (1-D) around index ``k`` (which is True)."""
    breaks = np.flatnonzero(~mask)
    below, above = breaks[breaks < k], breaks[breaks > k]
    return (int(below[-1]) + 1 if below.size else 0,
            int(above[0]) - 1 if above.size else mask.size - 1)


def _flat_run(padded: np.ndarray, i: int, j: int) -> tuple[int, int, int, int, float]:
    """Rows and columns (indices of ``padded``) of the flat top around (i, j): grown
    along the rows in column j first, then along the columns while the whole row run is
    level."""
    top = padded[i, j]
    lo_i, hi_i = _run(padded[:, j] == top, i)
    lo_j, hi_j = _run(np.all(padded[lo_i:hi_i + 1] == top, axis=0), j)
    return lo_i, hi_i, lo_j, hi_j, float(top)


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


def read_terrain_csv(path: str | Path) -> Terrain:
    """Read a terrain CSV (no header, integer cm); errors name file, row and column.

    The file, its size and its heights are bounded by :mod:`ptinto_opt.input_limits`."""
    path = Path(path)
    text = read_text_file(path, "terrain file", TerrainError, MAX_TERRAIN_FILE_BYTES)
    rows: list[list[int]] = []
    lines = text.splitlines()
    while lines and not lines[-1].strip():  # trailing blank lines, as editors leave them
        lines.pop()
    for r, line in enumerate(csv.reader(lines), start=1):
        if not line or all(not c.strip() for c in line):
            raise TerrainError(f"{path}: row {r}: empty row")
        check_size(r, len(line), f"{path}: row {r}")
        values = [int(cell) if cell.isascii() and cell.isdigit() and len(cell) < 5
                  else _height(cell.strip(), path, r, c)  # else the full check
                  for c, cell in enumerate(line, start=1)]
        if rows and len(values) != len(rows[0]):
            raise TerrainError(f"{path}: row {r}: {len(values)} columns, expected "
                               f"{len(rows[0])} like row 1 (ragged rows)")
        rows.append(values)
    if not rows:
        raise TerrainError(f"{path}: empty terrain file")
    return _with_default_start(np.array(rows, dtype=int), str(path))


def load_terrain(spec: str) -> Terrain:
    """A terrain from a specification (see the module docstring)."""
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
                       family.goal_y)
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
    floors = terrain.floor(feet)
    if np.ptp(floors) > 1e-12:
        heights = ", ".join(f"{100 * z:g}" for z in floors)
        raise StartError(
            f"{terrain.name}: start ({start_xy[0]:g} m, {start_xy[1]:g} m) is not flat: "
            f"the rest footprints of legs 1-6 stand on heights {heights} cm; the robot "
            "starts in the rest pose, so all six must be equal")
    return float(floors[0])


def check_coordinates(xy, what: str, error: type[PtintoError]) -> tuple[float, float]:
    """``xy`` as floats, or ``error`` unless both are finite and within +-100 km
    (PTINTO.md section 3: float precision stays far below 0.1 mm there)."""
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
