"""The block grid (PTINTO.md sections 3 and 9): block heights in cm, the blocks that hold
no foothold, whether the ground goes on outside the grid, and a survey's map frame.

Entry (i, j) of the grid (0-based) is the block covering x in [0.5 i, 0.5 i + 0.5) m and
y in [0.5 j, 0.5 j + 0.5) m. Outside the grid the floor is the plane Z = 0; on a survey
(``outside_is_ground`` False) no foot may stand there, nor on a no-foothold block.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ptinto_opt.robot.geometry import PTINTO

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


@dataclass(frozen=True)
class MapFrame:
    """Where a survey's blocks lie on the map (PTINTO.md section 9: map = local + (E0, N0,
    z0)).

    Attributes:
        crs: the projected CRS of the map coordinates ("EPSG:n" where it has a code, else
            WKT).
        origin_m: (E0, N0), the map coordinates of block (0, 0)'s corner [m].
        datum_m: z0, the map height of the blocks' zero [m].
        source_sha256: the SHA-256 of the surveyed file the blocks come from.
        max_roughness_cm: the largest span of samples a foothold block may hold [cm].
        min_valid_fraction: the least share of a foothold block's area holding samples.
    """

    crs: str
    origin_m: tuple[float, float]
    datum_m: float
    source_sha256: str = ""
    max_roughness_cm: float = 10.0
    min_valid_fraction: float = 0.5

    def to_local(self, east: float, north: float) -> tuple[float, float]:
        """Local (x, y) [m] of the map point (E, N) [m]."""
        return east - self.origin_m[0], north - self.origin_m[1]

    def to_map(self, x, y):
        """Map (E, N) [m] of local (x, y) [m] (numbers or arrays)."""
        return np.asarray(x) + self.origin_m[0], np.asarray(y) + self.origin_m[1]

@dataclass(frozen=True)
class Terrain:
    """A block terrain with its default start and goal.

    Attributes:
        heights_cm: block heights [cm], integer array of shape (rows along x, cols along y).
        name: how the user named it (``paper``, ``flat``, ``random:7`` or a path).
        start_xy: default start of the body centre [m]; None for a survey (it has none).
        goal_x: default goal: the body centre's x at least this [m]; NaN for none.
        no_foothold: where no foot may stand (blocks written ``37!``), bool array of the
            shape of ``heights_cm``; None for none.
        outside_is_ground: whether the plane Z = 0 outside the grid is ground a foot may
            stand on (False for a survey: there is no ground outside it).
        georef: a survey's map frame; None for a terrain of local blocks only.
        goal_y: with it, the default goal is the point (goal_x, goal_y) instead [m].
    """

    heights_cm: np.ndarray
    name: str
    start_xy: tuple[float, float] | None
    goal_x: float
    no_foothold: np.ndarray | None = None
    outside_is_ground: bool = True
    georef: MapFrame | None = None
    goal_y: float | None = None

    @cached_property
    def restricted(self) -> bool:
        """Whether some block, or the outside, holds no foothold (else every landing and
        check runs exactly as on the paper's ground)."""
        return not self.outside_is_ground or (self.no_foothold is not None
                                              and bool(self.no_foothold.any()))

    @cached_property
    def no_foothold_padded(self) -> np.ndarray:
        """Where no foot may stand, with the ring around the grid (the outside), bool
        (rows + 2, cols + 2)."""
        rows, cols = self.heights_cm.shape
        bad = np.full((rows + 2, cols + 2), not self.outside_is_ground)
        bad[1:-1, 1:-1] = False if self.no_foothold is None else self.no_foothold
        return bad

    def holds_foot(self, i: int, j: int) -> bool:
        """Whether block (i, j) (beyond the grid: the outside) may hold a foot."""
        rows, cols = self.heights_cm.shape
        return not self.no_foothold_padded[min(max(i + 1, 0), rows + 1),
                                           min(max(j + 1, 0), cols + 1)]

    def off_foothold(self, foot_xy: np.ndarray, half_width: float = PTINTO.foot_half_width
                     ) -> np.ndarray:
        """Whether a corner of the footprint at ``foot_xy`` ((..., 2) or (..., 3) [m])
        lies on a no-foothold block or outside a survey, bool (...)."""
        foot_xy = np.asarray(foot_xy, dtype=float)
        x, y = foot_xy[..., 0], foot_xy[..., 1]
        if not self.restricted:
            return np.zeros(x.shape, dtype=bool)
        side = np.array([-half_width, half_width]).reshape((2,) + (1,) * x.ndim)
        i, j = self._cells(x + side, y + side)
        return self.no_foothold_padded[i[:, None], j[None, :]].any(axis=(0, 1))

    @cached_property
    def heights(self) -> np.ndarray:
        """Block heights [m], shape (rows, cols)."""
        return self.heights_cm.astype(float) * 0.01

    @cached_property
    def heights_padded(self) -> np.ndarray:
        """Heights [m] with a ring of zeros around them: outside the grid Z = 0."""
        rows, cols = self.heights_cm.shape
        padded = np.zeros((rows + 2, cols + 2))
        padded[1:-1, 1:-1] = self.heights
        return padded

    def _cells(self, x, y) -> tuple[np.ndarray, np.ndarray]:
        """Indices into :attr:`heights_padded` of the blocks holding x and y (beyond the grid,
        its ring of zeros)."""
        rows, cols = self.heights_cm.shape
        return (np.minimum(np.maximum(block_index(x) + 1, 0), rows + 1),
                np.minimum(np.maximum(block_index(y) + 1, 0), cols + 1))

    def height_at(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Ground height at points (x, y) [m]; 0 outside the grid."""
        i, j = self._cells(x, y)
        return self.heights_padded[i, j]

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
        return self.heights_padded[i[:, None], j[None, :]].max(axis=(0, 1))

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


def flat_top(terrain: Terrain, i: int, j: int, reach: float
             ) -> tuple[float, float, float, float, float]:
    """(x0, x1, y0, y1, top) [m] of the flat rectangle of equal-height blocks holding
    block (i, j).

    Adjacent blocks of the same height form one flat top (their shared side is no edge a
    foot can slip off), so a landing keeps its margin from real edges only. The run is
    grown along x in column j, then along y while the x-run keeps that height; outside
    the grid the floor is Z = 0, so a zero-height run that leaves the grid is unbounded
    on that side (a no-foothold block of the same height ends a top, unless (i, j) is one
    itself; on a survey the outside holds none). The rectangle is cut to the 2 km window
    of :func:`_window` around the block: far beyond a leg's reach, anywhere within the
    +-100 km.

    Only the x-run's blocks in the reach rows around the block decide how far it grows
    along y: with ``n = ceil(reach / 0.5 m)`` blocks (at least 1), the rows (indices
    along x) are cut into cells of n, and block (i, j)'s reach rows are its cell's with
    2n more on either side (5n rows: the block at least twice ``reach`` inside them, and
    the blocks of one cell share them). Where a row of the x-run beyond them ends the
    y-run sooner than these rows do (a boulder far ahead in the strip), the rectangle is
    the y-run grown on the reach rows, and its x-run is cut to them. Elsewhere, and so on
    every grid of at most 3n rows (each of its rows lies within every block's reach
    rows), the rectangle is the one the x-run and its y-run give.

    Args:
        terrain: the blocks.
        i: the block's index along x (any integer; beyond the grid, the floor's block).
        j: the block's index along y.
        reach: how far from the block a foot landing on it may stand [m] (the landing
            chooser's: the swing reach ``PaceParams.max_reach_x`` plus the leg's length,
            femur and tibia).

    Returns:
        (x0, x1, y0, y1) the rectangle's sides [m], holding the block, and ``top`` its
        height [m].
    """
    rows, cols = terrain.heights_cm.shape
    wx, wy = _window(i), _window(j)
    n = max(1, math.ceil(round(reach / BLOCK, EDGE_DECIMALS)))
    r0, r1 = (i // n - 2) * n, (i // n + 3) * n - 1  # the reach rows (indices along x)
    # Beyond the ring of zeros around the grid every block is floor alike: a block
    # further out has the flat top of the ring block in its row or column, and the ring
    # row stands for every row beyond the grid.
    i, j = min(max(i, -1), rows), min(max(j, -1), cols)
    near = (min(max(r0, -1), rows) + 1, min(max(r1, -1), rows) + 1)  # padded indices
    bad = terrain.no_foothold_padded if terrain.restricted else None
    lo_i, hi_i, lo_j, hi_j, top = _flat_run(terrain.heights_padded, i + 1, j + 1, bad,
                                            near)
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
    parameter). Within 500 m of the origin it is [-1 km, 1 km].

    Args:
        k: the block's index along the axis.

    Returns:
        (low, high) the window's sides along the axis [m].
    """
    c = FLAT_WINDOW * math.floor((k + 0.5) * BLOCK / FLAT_WINDOW + 0.5)
    return c - FLAT_WINDOW, c + FLAT_WINDOW


def _run(mask: np.ndarray, k: int) -> tuple[int, int]:
    """The run of True in ``mask`` (1-D) around index ``k`` (which is True)."""
    breaks = np.flatnonzero(~mask)
    below, above = breaks[breaks < k], breaks[breaks > k]
    return (int(below[-1]) + 1 if below.size else 0,
            int(above[0]) - 1 if above.size else mask.size - 1)


def _flat_run(padded: np.ndarray, i: int, j: int, bad: np.ndarray | None,
              near: tuple[int, int]) -> tuple[int, int, int, int, float]:
    """Rows and columns (indices of ``padded``) of the flat top around (i, j).

    Args:
        padded: block heights [m] with the ring around the grid.
        i: the block's row (index along x).
        j: the block's column (index along y).
        bad: where no foot may stand (None: anywhere may): a level block must hold a
            foothold, unless (i, j) holds none itself.
        near: the first and last of the reach rows (they hold row i).

    Returns:
        (lo_i, hi_i, lo_j, hi_j, top): the first and last row and column, and the height
        [m]. The rows are the run of level blocks in column j; the columns the run over
        which all those rows are level, or, where the rows of the run beyond ``near``
        end it sooner than those within ``near`` do, the run over which these are level,
        and then the rows are those of the run within ``near``.
    """
    top = padded[i, j]
    level = padded == top if bad is None or bad[i, j] else (padded == top) & ~bad
    lo_i, hi_i = _run(level[:, j], i)
    lo_j, hi_j = _run(np.all(level[lo_i:hi_i + 1], axis=0), j)
    ni, xi = max(lo_i, near[0]), min(hi_i, near[1])
    if (ni, xi) != (lo_i, hi_i):
        mo_j, mi_j = _run(np.all(level[ni:xi + 1], axis=0), j)
        if (mo_j, mi_j) != (lo_j, hi_j):  # a row beyond the reach rows ended the run
            return ni, xi, mo_j, mi_j, float(top)
    return lo_i, hi_i, lo_j, hi_j, float(top)


def terrain_csv_text(terrain: Terrain) -> str:
    """The terrain CSV of ``terrain`` (section 3), a no-foothold block written ``37!``."""
    cells = terrain.heights_cm.astype(int).astype(str).astype(object)
    if terrain.no_foothold is not None:
        cells[terrain.no_foothold] = cells[terrain.no_foothold] + "!"
    return "".join(",".join(row) + "\n" for row in cells)
