"""Enclosures: ground the robot provably cannot leave (docs/passability.md, "Enclosures").

The wall bound of :mod:`ptinto_opt.terrain.passability` does not depend on the direction of
travel. Suppose every block next to the ground around the start (its 8 neighbours) is
more than :func:`~ptinto_opt.terrain.passability.climb_bound` above that ground's highest point.
Then no footprint ever reaches one of those blocks, the feet stay on that ground, and the
body stays within a foot's reach of it. A goal farther away is impassable, by every route.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ptinto_opt.robot.geometry import PTINTO
from ptinto_opt.terrain.ground import BLOCK, Terrain, block_index
from ptinto_opt.terrain.passability import climb_bound, foot_radius


@dataclass(frozen=True)
class Enclosure:
    """The ground around the start that no admissible motion leaves. Lengths in m.

    rows, columns: the enclosed blocks' extent (0-based, inclusive); g_min, g_max: their
    heights; wall: the lowest block around them; needed: wall - g_max; bound: the most a
    foot can reach above supported feet (:func:`climb_bound` of the spread); reach: how
    far the body centre can be from its feet; reason: one line for the user.
    """

    rows: tuple[int, int]
    columns: tuple[int, int]
    g_min: float
    g_max: float
    wall: float
    needed: float
    bound: float
    reach: float
    reason: str


def _labels(mask: np.ndarray) -> np.ndarray:
    from scipy.ndimage import label  # deferred: scipy

    return label(mask, structure=np.ones((3, 3), dtype=int))[0]


def enclosure_of(terrain: Terrain, feet: np.ndarray, goal) -> Enclosure | None:
    """The enclosure proof for a robot whose feet are at ``feet`` (world, (6, 3)) and a
    ``goal`` (:class:`~ptinto_opt.navigation.goals.Goal`), or None when none holds.

    For each height T above the start, the region is the 8-connected set of blocks lower
    than T holding the start's footprints; the plane outside the grid is one more
    (unbounded) block of height 0, so a region reaching the grid's edge proves nothing.
    """
    from scipy.ndimage import binary_dilation  # deferred: scipy

    rows, cols = terrain.heights_cm.shape
    padded = np.zeros((rows + 2, cols + 2))
    padded[1:-1, 1:-1] = terrain.heights
    hw = PTINTO.foot_half_width
    seeds = set()
    for fx, fy in np.asarray(feet, dtype=float)[:, :2]:
        for dx in (-hw, hw):
            for dy in (-hw, hw):
                i, j = int(block_index(fx + dx)) + 1, int(block_index(fy + dy)) + 1
                if not (1 <= i <= rows and 1 <= j <= cols):
                    return None  # a foot already on the plane around the grid
                seeds.add((i, j))
    start_top = max(padded[s] for s in seeds)
    reach = foot_radius()
    for t in np.unique(terrain.heights[terrain.heights > start_top]):
        labels = _labels(padded < t)
        ids = {labels[s] for s in seeds}
        if len(ids) != 1 or 0 in ids:
            continue
        region = labels == ids.pop()
        ring = np.zeros_like(region)
        ring[[0, -1], :] = True
        ring[:, [0, -1]] = True
        if (region & ring).any():
            return None  # the region reaches the plane around the grid: open
        walls = binary_dilation(region, structure=np.ones((3, 3), dtype=bool)) & ~region
        g_min, g_max = float(padded[region].min()), float(padded[region].max())
        wall = float(padded[walls].min())
        bound = climb_bound(g_max - g_min)
        if wall - g_max <= bound:
            continue
        ii, jj = np.nonzero(region)
        r0, r1, c0, c1 = ii.min() - 1, ii.max() - 1, jj.min() - 1, jj.max() - 1
        if _within_reach(region, goal, reach):
            return None
        return Enclosure((int(r0), int(r1)), (int(c0), int(c1)), g_min, g_max, wall,
                         wall - g_max, bound, reach, _reason(
                             r0, r1, c0, c1, g_min, g_max, wall, bound, reach))
    return None


def _within_reach(region: np.ndarray, goal, reach: float) -> bool:
    """Whether the goal may lie within ``reach`` of the region's blocks (padded indices)."""
    ii, jj = np.nonzero(region)
    x0, x1 = (ii - 1) * BLOCK, ii * BLOCK
    y0, y1 = (jj - 1) * BLOCK, jj * BLOCK
    if goal.is_line:
        return bool(x1.max() + reach >= goal.x)
    gx, gy = goal.x, goal.y
    dx = np.maximum(np.maximum(x0 - gx, gx - x1), 0.0)
    dy = np.maximum(np.maximum(y0 - gy, gy - y1), 0.0)
    return bool(np.hypot(dx, dy).min() <= reach + goal.radius)


def _reason(r0, r1, c0, c1, g_min, g_max, wall, bound, reach) -> str:
    return (f"impassable: the ground of rows {r0}-{r1}, columns {c0}-{c1} "
            f"({100 * g_min:g}-{100 * g_max:g} cm) is closed in by blocks at least "
            f"{100 * wall:g} cm high, {100 * (wall - g_max):.1f} cm above it, and no foot "
            f"can reach more than {100 * bound:.1f} cm above three supported feet at any "
            f"body tilt (docs/passability.md): no footprint ever leaves it, and the goal "
            f"lies more than {reach:.3f} m (a foot's reach) beyond it, by any route")
