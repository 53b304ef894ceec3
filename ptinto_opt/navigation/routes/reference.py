"""The benchmark's reference: the length of the shortest way of the body centre that keeps
a clearance from every block at least a given height tall (the same for every method).

A shortest path over the nodes of a square lattice (spacing ``resolution``, on the blocks'
edges when it divides 0.5 m, so that node distances from the blocks are exact) with the
48 moves of up to 4 nodes along x and y: in open ground such a path is at most
1/cos(7.02 deg) - 1 = 0.75 % longer than straight (the widest angle between two moves is
14.04 deg). It is then pulled tight by exact line-of-sight tests against the blocks, so
the length found is that of a true clear polyline, a few mm at most from the shortest.
"""

from __future__ import annotations

import math

import numpy as np

from ptinto_opt.errors import NoRoute, StartError
from ptinto_opt.navigation.goals import Goal
from ptinto_opt.navigation.routes.route import pull_tight
from ptinto_opt.terrain.ground import BLOCK, Terrain, check_coordinates

MAX_NODES = 250_000  # a larger window is searched on a coarser lattice
_REACH = 4


def _segment_rect_distance(a: np.ndarray, b: np.ndarray, rects: np.ndarray) -> np.ndarray:
    """Distance [m] of the segment a-b from each rectangle (x0, x1, y0, y1) of ``rects``."""
    x0, x1, y0, y1 = rects.T
    d = b - a
    # Clip the segment to each rectangle (Liang-Barsky): an overlap is distance 0.
    t0, t1 = np.zeros(len(rects)), np.ones(len(rects))
    hit = np.ones(len(rects), dtype=bool)
    for k, lo, hi in ((0, x0, x1), (1, y0, y1)):
        p = a[k]
        if d[k] == 0:
            hit &= (p >= lo) & (p <= hi)
            continue
        ta, tb = (lo - p) / d[k], (hi - p) / d[k]
        t0, t1 = np.maximum(t0, np.minimum(ta, tb)), np.minimum(t1, np.maximum(ta, tb))
    hit &= t0 <= t1

    def point_rect(p: np.ndarray) -> np.ndarray:
        return np.hypot(np.maximum(np.maximum(x0 - p[0], 0), p[0] - x1),
                        np.maximum(np.maximum(y0 - p[1], 0), p[1] - y1))

    best = np.minimum(point_rect(a), point_rect(b))
    dd = float(d @ d)
    if dd > 0:
        for cx, cy in ((x0, y0), (x0, y1), (x1, y0), (x1, y1)):
            t = np.clip(((cx - a[0]) * d[0] + (cy - a[1]) * d[1]) / dd, 0.0, 1.0)
            best = np.minimum(best, np.hypot(a[0] + t * d[0] - cx, a[1] + t * d[1] - cy))
    return np.where(hit, 0.0, best)


def _clear(a, b, rects: np.ndarray, clearance: float) -> bool:
    return not rects.size or bool(
        (_segment_rect_distance(np.asarray(a), np.asarray(b), rects) >= clearance - 1e-9).all())


def _pull(pts: list[np.ndarray], rects: np.ndarray, clearance: float) -> list[np.ndarray]:
    """String pulling with exact line of sight, repeated until no point can go."""
    while True:
        keep = pull_tight(len(pts), lambda i, j, q=pts: _clear(q[i], q[j], rects, clearance))
        if len(keep) == len(pts):
            return pts
        pts = [pts[k] for k in keep]


def _length(pts) -> float:
    return float(np.hypot(*np.diff(np.array(pts), axis=0).T).sum())


def shortest_clear_length(terrain: Terrain, start_xy, goal: Goal,
                          obstacle_height: float = 1.5, clearance: float = 1.2,
                          resolution: float = 0.05) -> float:
    """Length [m] of the shortest way of the body centre from ``start_xy`` to ``goal`` (a
    line: to x = X; a point: to the point itself) keeping ``clearance`` [m] from every
    block at least ``obstacle_height`` [m] tall; NoRoute when none exists."""
    from scipy.ndimage import distance_transform_edt
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import dijkstra

    start = np.array(check_coordinates(start_xy, "start", StartError))
    end = np.array([goal.x, start[1]]) if goal.is_line else goal.point
    if goal.is_line and start[0] >= goal.x:
        return 0.0
    ti, tj = np.nonzero(terrain.heights_cm >= 100 * obstacle_height - 1e-6)
    rects = np.stack([ti * BLOCK, ti * BLOCK + BLOCK, tj * BLOCK, tj * BLOCK + BLOCK], axis=1
                     ).astype(float)
    closed = f"{terrain.name}: no way keeps {clearance:g} m from the blocks of at least " \
             f"{100 * obstacle_height:g} cm"
    for what, p in (("start", start), ("goal", end if not goal.is_line else None)):
        if p is not None and rects.size and not _clear(p, p, rects, clearance):
            raise NoRoute(f"{closed}: the {what} ({p[0]:g} m, {p[1]:g} m) is closer")
    if _clear(start, end, rects, clearance):
        return _length([start, end])
    res = resolution
    pad = clearance + 3 * res
    # The blocks with the clearance around them, and the start and goal: beyond that
    # window the way is straight, so an end too far for the lattice is reached from the
    # window's nearest point.
    lo = rects[:, [0, 2]].min(axis=0) - pad - 3 * res
    hi = rects[:, [1, 3]].max(axis=0) + pad + 3 * res
    all_lo = np.minimum(lo, np.minimum(start, end))
    all_hi = np.maximum(hi, np.maximum(start, end))
    if float(np.prod(all_hi - all_lo)) <= MAX_NODES * res ** 2:
        lo, hi = all_lo, all_hi
    if goal.is_line:
        hi[0] = min(hi[0], goal.x + 2 * res)
    s_in, e_in = np.clip(start, lo, hi), np.clip(end, lo, hi)
    res = max(res, math.sqrt(float(np.prod(hi - lo)) / MAX_NODES))
    k0 = np.floor(lo / res).astype(int)
    nx, ny = (np.ceil(hi / res).astype(int) - k0 + 1)
    xs, ys = (k0[0] + np.arange(nx)) * res, (k0[1] + np.arange(ny)) * res
    tall = np.zeros((terrain.heights_cm.shape[0] + 2, terrain.heights_cm.shape[1] + 2), bool)
    tall[ti + 1, tj + 1] = True

    def blocks(v: np.ndarray, n: int) -> list[np.ndarray]:  # the blocks a node touches
        return [np.clip(np.floor(v / BLOCK + s).astype(int) + 1, 0, n + 1) for s in (-1e-9, 1e-9)]

    bx, by = blocks(xs, tall.shape[0] - 2), blocks(ys, tall.shape[1] - 2)
    inside = np.zeros((nx, ny), dtype=bool)
    for ix in bx:
        for iy in by:
            inside |= tall[ix[:, None], iy[None, :]]
    free = distance_transform_edt(~inside) * res >= clearance - 1e-9
    src, dst, wts = [], [], []
    for dx in range(_REACH + 1):
        for dy in range(-_REACH, _REACH + 1):
            if math.gcd(dx, dy) != 1 or not (dx > 0 or dy > 0):
                continue
            a = free[max(0, -dx):nx + min(0, -dx), max(0, -dy):ny + min(0, -dy)]
            b = free[max(0, dx):nx + min(0, dx), max(0, dy):ny + min(0, dy)]
            i, j = np.nonzero(a & b)
            i, j = i + max(0, -dx), j + max(0, -dy)
            ok = free[(2 * i + dx) // 2, (2 * j + dy) // 2]  # a node at the move's middle
            src.append((i * ny + j)[ok])
            dst.append(((i + dx) * ny + j + dy)[ok])
            wts.append(np.full(int(ok.sum()), res * math.hypot(dx, dy)))
    n = nx * ny
    node_xy = np.stack(np.meshgrid(xs, ys, indexing="ij"), axis=-1).reshape(-1, 2)
    near = np.flatnonzero(free.ravel() & (np.hypot(*(node_xy - s_in).T) <= 2 * res))
    src.append(np.full(near.size, n))
    dst.append(near)
    wts.append(np.hypot(*(node_xy[near] - s_in).T) + 1e-12)
    graph = csr_matrix((np.concatenate(wts), (np.concatenate(src), np.concatenate(dst))),
                       shape=(n + 1, n + 1))
    cost, pred = dijkstra(graph, directed=False, indices=n, return_predecessors=True)
    cost = cost[:n]
    if goal.is_line:
        cand = np.flatnonzero(free.ravel() & (node_xy[:, 0] >= min(goal.x, xs[-1])))
        score = cost[cand] + (goal.x - node_xy[cand, 0])  # on along +x, or less beyond
    else:
        cand = np.flatnonzero(free.ravel() & (np.hypot(*(node_xy - e_in).T) <= 2 * res))
        score = cost[cand] + np.hypot(*(node_xy[cand] - e_in).T)
    if not np.isfinite(score).any():
        raise NoRoute(f"{closed}: the {'goal' if np.isfinite(cost).sum() > n / 2 else 'start'}"
                      " is closed in")
    nodes = [int(cand[np.argmin(score)])]
    while nodes[-1] != n:
        nodes.append(int(pred[nodes[-1]]))
    pts = [start, s_in, *node_xy[nodes[-2::-1]]]
    if goal.is_line:
        pts.append(np.array([max(pts[-1][0], goal.x), pts[-1][1]]))
    else:
        pts += [e_in, end]
    pts = _pull(pts, rects, clearance)
    sag = (1.05 * _REACH * res) ** 2 / (8 * clearance)  # a lattice move's cut into a corner
    if not all(_clear(a, b, rects, clearance - sag)
               for a, b in zip(pts[:-1], pts[1:], strict=True)):
        raise NoRoute(f"{closed}: none found on a lattice of {res:g} m (the window is too "
                      "large for a finer one)")
    if goal.is_line:
        for k in range(1, len(pts)):
            if pts[k][0] >= goal.x:
                a, b = pts[k - 1], pts[k]
                t = 0.0 if b[0] == a[0] else (goal.x - a[0]) / (b[0] - a[0])
                pts = [*pts[:k], a + t * (b - a)]
                break
    return _length(pts)
