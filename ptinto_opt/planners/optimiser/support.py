"""The stability margins of a support polygon, as the pace problems constrain them: the
CoM's signed distances to the lines of its edges, positive inside (CasADi expressions).

A tripod's support is a triangle (:func:`triangle_margins`); where one leg or two swing,
four or five feet stand and their polygon takes its corners in the legs' order around the
body (:func:`.swing_sets.standing`, :func:`polygon_margins`).
"""

from __future__ import annotations

import casadi as ca


def triangle_margins(point: ca.SX, tri: ca.SX) -> ca.SX:
    """Signed distances of ``point`` to the three edges of ``tri``, positive inside,
    whatever the triangle's orientation.

    Args:
        point: the point (x, y) [m].
        tri: the corners (x, y per column, 2x3) [m].

    Returns:
        One signed distance per edge (corner 1 to 2, 2 to 3, 3 to 1) [m].
    """
    a, b, c = tri[:, 0], tri[:, 1], tri[:, 2]
    area = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
    out = []
    for p, q in ((a, b), (b, c), (c, a)):
        e = q - p
        cross = e[0] * (point[1] - p[1]) - e[1] * (point[0] - p[0])
        out.append(ca.sign(area) * cross / ca.norm_2(e))
    return ca.vertcat(*out)


def polygon_margins(point: ca.SX, poly: ca.SX) -> ca.SX:
    """Signed distances [m] of ``point`` (2) to the lines of the k edges of the polygon
    ``poly`` (2xk, its corners in turn, k >= 3), positive inside, whatever the polygon's
    orientation; a triangle's are :func:`triangle_margins`.

    For a convex polygon the least of them is the signed distance to its boundary inside
    (and negative outside). For a simple polygon that is not convex, all of them positive
    put the point inside it, at least the least of them from its boundary: a conservative
    margin of any hull containing the polygon.

    Args:
        point: the point (x, y) [m].
        poly: the corners (x, y per column) [m], in order around the polygon.

    Returns:
        One signed distance per edge (corner i to corner i + 1, the last to the first) [m].
    """
    k = poly.shape[1]
    if k == 3:
        return triangle_margins(point, poly)
    corners = [poly[:, i] for i in range(k)]
    edges = list(zip(corners, corners[1:] + corners[:1], strict=True))
    # Twice the signed area (shoelace): its sign is the orientation.
    area = sum((p[0] * q[1] - q[0] * p[1] for p, q in edges[1:]),
               edges[0][0][0] * edges[0][1][1] - edges[0][1][0] * edges[0][0][1])
    out = []
    for p, q in edges:
        e = q - p
        cross = e[0] * (point[1] - p[1]) - e[1] * (point[0] - p[0])
        out.append(ca.sign(area) * cross / ca.norm_2(e))
    return ca.vertcat(*out)
