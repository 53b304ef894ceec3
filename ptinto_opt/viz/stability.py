"""Support polygon (for drawing) and the static stability margin (PTINTO.md section 5).

The margin itself is the checker's (:func:`ptinto_opt.checker.stability_margins`), so the
pictures show exactly the quantity the checks and summaries report: the signed horizontal
distance from the centre of mass to the nearest edge of the convex hull of the supported
feet, positive inside (-inf with fewer than three non-collinear supported feet).
"""

from __future__ import annotations

import numpy as np

from ..checker import stability_margins, support_margin

__all__ = ["stability_margins", "support_hull", "support_margin"]


def support_hull(points_xy: np.ndarray) -> np.ndarray:
    """Convex hull of 2-D points, counter-clockwise, no repeated end (Andrew's chain).

    Returns (m, 2); m < 3 when the points are fewer than three or collinear.
    """
    pts = sorted({(float(x), float(y)) for x, y in np.asarray(points_xy)[:, :2]})
    if len(pts) <= 2:
        return np.array(pts, dtype=float).reshape(-1, 2)

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: list[tuple[float, float]] = []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 1e-15:
            lower.pop()
        lower.append(p)
    upper: list[tuple[float, float]] = []
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 1e-15:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1], dtype=float)
