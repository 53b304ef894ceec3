"""What lies where a run got stuck, for the reasons of blocked runs: the blocks ahead of
the front feet (a walk along +x) or along the way's direction."""

from __future__ import annotations

import math

import numpy as np

from ptinto_opt.planners.optimiser.densify import Knot
from ptinto_opt.terrain.ground import Terrain, block_index


def blocks_along(terrain: Terrain, knot: Knot, direction) -> str:
    """The blocks (row, column) [cm] the body would pass over within 2 m along
    ``direction`` (none: around it)."""
    d = np.asarray(direction, dtype=float)
    where = "ahead of the body along its way"
    if not d.any():
        d, where = np.array([math.cos(knot.yaw), math.sin(knot.yaw)]), "ahead of the body"
    seen: dict[tuple[int, int], int] = {}
    for k in range(1, 9):  # every 25 cm
        x, y = knot.body[:2] + 0.25 * k * d
        block = (int(block_index(x)), int(block_index(y)))
        if block not in seen:
            seen[block] = round(100 * float(terrain.height_at(np.array([x]),
                                                                np.array([y]))[0]))
    parts = [f"({i}, {j}): {h} cm" for (i, j), h in seen.items()]
    return f"the blocks {where} (row, column), within 2 m: " + ", ".join(parts)


def blocks_ahead(terrain: Terrain, knot: Knot) -> str:
    """The block rows under and just ahead of the front feet, with their heights [cm]."""
    front = float(knot.feet[:, 0].max())
    rows = range(int(block_index(front)), int(block_index(front)) + 2)
    y0, y1 = knot.feet[:, 1].min(), knot.feet[:, 1].max()
    parts = []
    for i in rows:
        cols = range(int(block_index(y0)), int(block_index(y1)) + 1)
        h = [terrain.height_at(np.array([0.5 * i + 0.25]), np.array([0.5 * j + 0.25]))[0]
             for j in cols]
        lo, hi = round(100 * min(h)), round(100 * max(h))
        span = f"{lo} cm" if lo == hi else f"{lo}-{hi} cm"
        parts.append(f"row {i} (blocks {cols.start}-{cols.stop - 1}): {span}")
    return "under and ahead of the front feet " + ", ".join(parts)
