"""Support polygon (for drawing) and the static stability margin (PTINTO.md section 5).

The margin itself is the checker's (:func:`ptinto_opt.verify.checker.stability_margins`), so the
pictures show exactly the quantity the checks and summaries report: the signed horizontal
distance from the centre of mass to the nearest edge of the convex hull of the supported
feet, positive inside (-inf with fewer than three non-collinear supported feet).
"""

from __future__ import annotations

import numpy as np

from ptinto_opt.verify.checker import convex_hull, stability_margins, support_margin

__all__ = ["stability_margins", "support_hull", "support_margin"]


def support_hull(points_xy: np.ndarray) -> np.ndarray:
    """Convex hull of 2-D points (the first two columns), counter-clockwise, no repeated end.

    The checker's hull (:func:`ptinto_opt.verify.checker.convex_hull`) of the distinct points, as a
    float (m, 2) array; m < 3 when the points are fewer than three or collinear.
    """
    pts = sorted({(float(x), float(y)) for x, y in np.asarray(points_xy)[:, :2]})
    return convex_hull(np.array(pts, dtype=float).reshape(-1, 2))
