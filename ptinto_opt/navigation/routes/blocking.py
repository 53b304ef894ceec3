"""The words of a NoRoute: the region of steps (and avoided rectangles) that closes a
start or a goal off, in metres, block rows and columns and heights, with the rule."""

from __future__ import annotations

import numpy as np

from ptinto_opt.navigation.routes.lattice import Lattice, Rect
from ptinto_opt.terrain.ground import Terrain, block_index


def blocking_region(terrain: Terrain, lat: Lattice, cells: np.ndarray,
                    avoid: tuple[Rect, ...], params) -> str:
    """What closes off the cells ``cells`` (flat indices): the extent of the marked points
    nearest to those of them within the clearance band, the blocks there, the rule."""
    from scipy.ndimage import binary_dilation

    nx, ny = lat.shape
    mask = np.zeros(nx * ny, dtype=bool)
    mask[cells] = True
    mask = binary_dilation(mask.reshape(nx, ny), structure=np.ones((3, 3), dtype=bool))
    band = mask & (lat.dist[1::2, 1::2] < lat.clearance + 2 * lat.res)
    i, j = np.nonzero(band)
    rule = (f"(a route crosses no step over {100 * params.max_step:g} cm and keeps the "
            f"body centre {params.clearance:g} m from each)")
    if lat.nearest is None or not i.size:
        return f"no step nearby {rule}"
    a, b = lat.nearest[0][2 * i + 1, 2 * j + 1], lat.nearest[1][2 * i + 1, 2 * j + 1]
    pts = np.unique(lat.half_point(a, b), axis=0)
    h = lat.res / 2
    in_avoid = np.zeros(len(pts), dtype=bool)
    used = []
    for r in avoid:
        inside = ((pts[:, 0] >= r[0] - h) & (pts[:, 0] <= r[1] + h)
                  & (pts[:, 1] >= r[2] - h) & (pts[:, 1] <= r[3] + h))
        if inside.any():
            used.append(r)
        in_avoid |= inside
    parts = []
    steps = pts[~in_avoid]
    if steps.size:
        parts.append("untraversable steps " + _extent(terrain, steps, h))
    if used:
        parts.append("the avoided area" + "s" * (len(used) > 1) + " " + ", ".join(
            f"x {r[0]:.2f}-{r[1]:.2f} m, y {r[2]:.2f}-{r[3]:.2f} m" for r in used))
    return " and ".join(parts) + " " + rule


def _extent(terrain: Terrain, pts: np.ndarray, h: float) -> str:
    """'in x .. m, y .. m (blocks in rows .., columns .., .. cm high: steps of .. cm)' of
    step points: the blocks named are the high sides of the steps."""
    (x0, y0), (x1, y1) = pts.min(axis=0), pts.max(axis=0)
    out = f"in x {x0:.2f}-{x1:.2f} m, y {y0:.2f}-{y1:.2f} m"
    e = h / 2
    probes = np.array([pts + (sx, sy) for sx in (-e, e) for sy in (-e, e)])  # (4, n, 2)
    z = terrain.height_at(probes[..., 0], probes[..., 1])
    high = np.argmax(z, axis=0)
    top = probes[high, np.arange(len(pts))]
    step_cm = np.rint(100 * (z.max(axis=0) - z.min(axis=0))).astype(int)
    i, j = block_index(top[:, 0]), block_index(top[:, 1])
    rows, cols = terrain.heights_cm.shape
    inside = (i >= 0) & (i < rows) & (j >= 0) & (j < cols)
    if not inside.any():
        return out + " (outside the grid)"
    hs = terrain.heights_cm[i[inside], j[inside]]
    return (out + f" (blocks in {_span(i[inside], 'row')}, {_span(j[inside], 'column')}, "
            f"{_span(hs)} cm high: steps of {_span(step_cm)} cm)")


def _span(v: np.ndarray, what: str = "") -> str:
    """'lo-hi' of ``v`` ('row 8', 'rows 4-11' with ``what``)."""
    lo, hi = int(v.min()), int(v.max())
    span = f"{lo}" if lo == hi else f"{lo}-{hi}"
    return span if not what else f"{what}{'s' * (lo != hi)} {span}"
