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
    block (i, j), within a window a leg's reach around it.

    Adjacent blocks of the same height form one flat top (their shared side is no edge a
    foot can slip off), so a landing keeps its margin from real edges only. The window:
    with ``n = ceil(reach / 0.5 m)`` blocks (at least 1), the grid is cut into cells of
    n x n blocks, and block (i, j)'s window is its cell with n blocks more on every side
    (3n x 3n blocks): the block lies at least ``reach`` (to the whole block) inside it,
    and the blocks of one cell share it, so they share one flat top where they share
    level ground (the landing candidates count such blocks as one). Only the ground in
    the window decides the rectangle; ground beyond it, however near the block's row or
    column, never cuts it. The rectangle is grown both ways, along x in column j and then
    along y while the whole x-run is level, and along y in row i and then along x while
    the whole y-run is level; the one of larger area is returned (the x-first one on a
    tie). Outside the grid the floor is Z = 0 (on a survey there is no foothold, and a
    top ends at the grid's edge); a no-foothold block of the same height ends a top,
    unless (i, j) is one itself. On level ground the rectangle is the whole window, of
    one size everywhere (the optimiser's slacks to its sides alike at the origin and at
    99 km).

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
    n = max(1, math.ceil(round(reach / BLOCK, EDGE_DECIMALS)))
    i0, j0 = (i // n - 1) * n, (j // n - 1) * n  # the window's first block
    # Indices into the padded grids of the window's blocks: beyond the ring around the
    # grid every block is the ring's (the floor, or no ground on a survey).
    wi = np.clip(np.arange(i0, i0 + 3 * n) + 1, 0, rows + 1)
    wj = np.clip(np.arange(j0, j0 + 3 * n) + 1, 0, cols + 1)
    heights = terrain.heights_padded[np.ix_(wi, wj)]
    bad = terrain.no_foothold_padded[np.ix_(wi, wj)] if terrain.restricted else None
    lo_i, hi_i, lo_j, hi_j, top = _flat_run(heights, i - i0, j - j0, bad)
    return (float((i0 + lo_i) * BLOCK), float((i0 + hi_i + 1) * BLOCK),
            float((j0 + lo_j) * BLOCK), float((j0 + hi_j + 1) * BLOCK), top)


def _run(mask: np.ndarray, k: int) -> tuple[int, int]:
    """The run of True in ``mask`` (1-D) around index ``k`` (which is True)."""
    breaks = np.flatnonzero(~mask)
    below, above = breaks[breaks < k], breaks[breaks > k]
    return (int(below[-1]) + 1 if below.size else 0,
            int(above[0]) - 1 if above.size else mask.size - 1)


def _flat_run(heights: np.ndarray, i: int, j: int, bad: np.ndarray | None = None
              ) -> tuple[int, int, int, int, float]:
    """Rows and columns (indices of ``heights``, a window of blocks) of the flat top
    around (i, j): the larger of the rectangle grown along the rows in column j first,
    then along the columns while the whole row run is level, and the one grown along the
    columns first (the rows-first one on a tie). With ``bad``, a level block must also
    hold a foothold, unless (i, j) holds none itself."""
    top = heights[i, j]
    level = heights == top if bad is None or bad[i, j] else (heights == top) & ~bad
    lo_i, hi_i = _run(level[:, j], i)
    lo_j, hi_j = _run(np.all(level[lo_i:hi_i + 1], axis=0), j)
    mo_j, ni_j = _run(level[i, :], j)
    mo_i, ni_i = _run(np.all(level[:, mo_j:ni_j + 1], axis=1), i)
    if (ni_i - mo_i + 1) * (ni_j - mo_j + 1) > (hi_i - lo_i + 1) * (hi_j - lo_j + 1):
        return mo_i, ni_i, mo_j, ni_j, float(top)
    return lo_i, hi_i, lo_j, hi_j, float(top)


def terrain_csv_text(terrain: Terrain) -> str:
    """The terrain CSV of ``terrain`` (section 3), a no-foothold block written ``37!``."""
    cells = terrain.heights_cm.astype(int).astype(str).astype(object)
    if terrain.no_foothold is not None:
        cells[terrain.no_foothold] = cells[terrain.no_foothold] + "!"
    return "".join(",".join(row) + "\n" for row in cells)
