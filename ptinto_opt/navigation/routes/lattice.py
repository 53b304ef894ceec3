"""The route lattice: square cells over the terrain and the plane Z = 0 around it, the
untraversable steps between them, and each point's distance from the nearest step.

Cell (i, j) is centred at ``origin + res (i, j)``; its sides lie on multiples of ``res``
(so, for res dividing 0.5 m, on the blocks' edges). Distances are computed on the
half-cell lattice (cell centres, corners and side midpoints): a step is the side between
two 4-neighbouring cells whose ground differs by more than ``max_step``, sampled at its two
corners and its midpoint, so a distance is at most ``(res/4)^2 / (2 d)`` too long (under
2 mm at d = 1.2 m, res = 0.25 m).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ptinto_opt.terrain.ground import Terrain

Rect = tuple[float, float, float, float]  # (x0, x1, y0, y1) [m]
_TOL = 1e-6  # [m] a distance this much below the clearance still keeps it


@dataclass(frozen=True)
class Lattice:
    """Cells over a window of the world, their ground and the steps' distance field.

    Attributes:
        origin: world xy of cell (0, 0)'s centre [m].
        res: cell side [m].
        ground: ground height at each cell's centre [m], shape (nx, ny).
        blocked: cells beside an untraversable step or with their centre in an avoided
            rectangle.
        marked: half-lattice points on a step or in an avoided rectangle, (2nx+1, 2ny+1).
        dist: distance [m] of each half-lattice point from the nearest marked point (inf
            without any).
        nearest: (2, 2nx+1, 2ny+1) half-lattice indices of that nearest marked point.
        clearance: the least distance [m] of a free cell's centre from any marked point.
    """

    origin: np.ndarray
    res: float
    ground: np.ndarray
    blocked: np.ndarray
    marked: np.ndarray
    dist: np.ndarray
    nearest: np.ndarray | None
    clearance: float

    @property
    def shape(self) -> tuple[int, int]:
        return self.ground.shape

    @cached_property
    def free(self) -> np.ndarray:
        """Cells the body centre may be at: clear of every step by ``clearance``."""
        return (self.dist[1::2, 1::2] >= self.clearance - _TOL) & ~self.blocked

    def centres(self, i, j) -> np.ndarray:
        """World xy of cells (i, j), shape (..., 2) [m]."""
        return np.stack([self.origin[0] + self.res * np.asarray(i, dtype=float),
                         self.origin[1] + self.res * np.asarray(j, dtype=float)], axis=-1)

    def cell_of(self, xy) -> tuple[np.ndarray, np.ndarray]:
        """Indices of the cells holding points ``xy`` (..., 2), clipped to the window."""
        xy = np.asarray(xy, dtype=float)
        nx, ny = self.shape
        i = np.floor((xy[..., 0] - self.origin[0]) / self.res + 0.5).astype(int)
        j = np.floor((xy[..., 1] - self.origin[1]) / self.res + 0.5).astype(int)
        return np.clip(i, 0, nx - 1), np.clip(j, 0, ny - 1)

    def half_point(self, a, b) -> np.ndarray:
        """World xy of half-lattice points (a, b) [m]."""
        h = self.res / 2
        return np.stack([self.origin[0] - h + h * np.asarray(a, dtype=float),
                         self.origin[1] - h + h * np.asarray(b, dtype=float)], axis=-1)

    def dist_at(self, xy) -> np.ndarray:
        """Distance [m] of points ``xy`` (..., 2) from the nearest step, interpolated
        bilinearly on the half-cell lattice (points beyond the window: its border)."""
        xy = np.asarray(xy, dtype=float)
        if self.nearest is None:
            return np.full(xy.shape[:-1], np.inf)
        h = self.res / 2
        fa = (xy[..., 0] - self.origin[0] + h) / h
        fb = (xy[..., 1] - self.origin[1] + h) / h
        na, nb = self.dist.shape
        fa, fb = np.clip(fa, 0, na - 1), np.clip(fb, 0, nb - 1)
        a0 = np.minimum(np.floor(fa).astype(int), na - 2)
        b0 = np.minimum(np.floor(fb).astype(int), nb - 2)
        ta, tb = fa - a0, fb - b0
        d = self.dist
        return ((1 - ta) * (1 - tb) * d[a0, b0] + ta * (1 - tb) * d[a0 + 1, b0]
                + (1 - ta) * tb * d[a0, b0 + 1] + ta * tb * d[a0 + 1, b0 + 1])

    def samples(self, a, b) -> np.ndarray:
        """Points every res/4 or closer along the segment a-b, both ends included."""
        a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
        n = max(1, math.ceil(float(np.hypot(*(b - a))) / (self.res / 4)))
        t = np.linspace(0.0, 1.0, n + 1)[:, None]
        return a + t * (b - a)

    def segment_clear(self, a, b, relax: tuple[np.ndarray, float] | None = None) -> bool:
        """True when every point of the segment a-b keeps the clearance (to sampling).

        ``relax`` (xy, d): near a start that is only d [m] from a step, a point p needs
        min(clearance, d + |p - xy| / 2) only, so a route may lead away from the step it
        starts beside (at up to 60 deg from straight away) but nowhere closer to it.
        """
        pts = self.samples(a, b)
        need = np.full(len(pts), self.clearance)
        if relax is not None:
            need = np.minimum(need, relax[1] + 0.5 * np.hypot(*(pts - relax[0]).T))
        if not (self.dist_at(pts) >= need - _TOL).all():
            return False
        firm = need >= self.res / 2  # the start's own cell may lie beside a step
        return not self.blocked[self.cell_of(pts[firm])].any()

    def segment_cost(self, a, b, w_climb: float) -> float:
        """Length [m] of the segment a-b plus ``w_climb`` times the height it climbs and
        descends over the cells it crosses."""
        pts = self.samples(a, b)
        climb = float(np.abs(np.diff(self.ground[self.cell_of(pts)])).sum())
        return float(np.hypot(*(np.asarray(b) - np.asarray(a)))) + w_climb * climb


def window(terrain: Terrain, points: list, margin: float, x_max: float | None
           ) -> tuple[float, float, float, float]:
    """(x0, x1, y0, y1) [m]: the grid and ``points`` with ``margin`` around them; x
    limited to ``x_max`` when given (a line goal: nothing beyond it is needed)."""
    rows, cols = terrain.heights_cm.shape
    pts = np.array([[0.0, 0.0], [rows * 0.5, cols * 0.5], *points], dtype=float)
    x0, y0 = pts.min(axis=0) - margin
    x1, y1 = pts.max(axis=0) + margin
    if x_max is not None:
        x1 = min(x1, x_max)
    return float(x0), float(x1), float(y0), float(y1)


def build_lattice(terrain: Terrain, box: tuple[float, float, float, float], res: float,
                  max_step: float, clearance: float, avoid: tuple[Rect, ...] = ()
                  ) -> Lattice:
    """The lattice over ``box`` (x0, x1, y0, y1) [m] with cells of side ``res``."""
    from scipy.ndimage import distance_transform_edt

    x0, x1, y0, y1 = box
    i0, j0 = math.floor(x0 / res), math.floor(y0 / res)
    nx, ny = max(2, math.ceil(x1 / res) - i0), max(2, math.ceil(y1 / res) - j0)
    origin = np.array([(i0 + 0.5) * res, (j0 + 0.5) * res])
    ii, jj = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
    xy = np.stack([origin[0] + res * ii, origin[1] + res * jj], axis=-1)
    ground = terrain.height_at(xy[..., 0], xy[..., 1])
    blocked = np.zeros((nx, ny), dtype=bool)
    marked = np.zeros((2 * nx + 1, 2 * ny + 1), dtype=bool)
    # Steps between (i, j) and (i + 1, j): the side at half index 2i + 2, rows 2j..2j+2.
    si, sj = np.nonzero(np.abs(np.diff(ground, axis=0)) > max_step + 1e-9)
    blocked[si, sj] = blocked[si + 1, sj] = True
    for off in range(3):
        marked[2 * si + 2, 2 * sj + off] = True
    si, sj = np.nonzero(np.abs(np.diff(ground, axis=1)) > max_step + 1e-9)
    blocked[si, sj] = blocked[si, sj + 1] = True
    for off in range(3):
        marked[2 * si + off, 2 * sj + 2] = True
    h = res / 2
    if terrain.restricted:  # no foot may stand there: untraversable ground (section 9)
        ha, hb = np.meshgrid(origin[0] + h * (np.arange(2 * nx + 1) - 1),
                             origin[1] + h * (np.arange(2 * ny + 1) - 1), indexing="ij")
        off = terrain.off_foothold(np.stack([ha, hb], axis=-1), 0.0)
        marked |= off
        blocked |= off[1::2, 1::2]
    for rx0, rx1, ry0, ry1 in avoid:
        a = np.arange(math.ceil((rx0 - origin[0] + h) / h - 1e-9),
                      math.floor((rx1 - origin[0] + h) / h + 1e-9) + 1)
        b = np.arange(math.ceil((ry0 - origin[1] + h) / h - 1e-9),
                      math.floor((ry1 - origin[1] + h) / h + 1e-9) + 1)
        a, b = a[(a >= 0) & (a <= 2 * nx)], b[(b >= 0) & (b <= 2 * ny)]
        if not (a.size and b.size):  # smaller than the half lattice: its nearest point
            fa = round((0.5 * (rx0 + rx1) - origin[0] + h) / h)
            fb = round((0.5 * (ry0 + ry1) - origin[1] + h) / h)
            if 0 <= fa <= 2 * nx and 0 <= fb <= 2 * ny:
                marked[fa, fb] = True
            continue
        marked[a[0]:a[-1] + 1, b[0]:b[-1] + 1] = True
        inside = ((xy[..., 0] >= rx0) & (xy[..., 0] <= rx1)
                  & (xy[..., 1] >= ry0) & (xy[..., 1] <= ry1))
        blocked |= inside
    if marked.any():
        d, nearest = distance_transform_edt(~marked, return_indices=True)
        dist = d * h
    else:
        dist, nearest = np.full(marked.shape, np.inf), None
    return Lattice(origin, res, ground, blocked, marked, dist, nearest, clearance)
