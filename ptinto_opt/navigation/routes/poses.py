"""Routes over the body's poses (x, y, psi): where the robot's footprint fits
(docs/routes.md, "Routes in the robot's footprint"; PTINTO.md section 11).

The search is Dijkstra (``scipy.sparse.csgraph.dijkstra``) on a lattice of poses: body
centres every ``resolution`` (on multiples of it) times ``headings`` headings over
[0, pi) (the footprint is symmetric under a half turn). A pose is admissible when the
footprint (:func:`~ptinto_opt.robot.footprint.route_footprint`, rest pose and
``footprint_margin``) turned to its heading holds no point of an untraversable step
(sampled every 5 cm: the footprint's correlation with the step points, by FFT).
Successors: the 16 moves of up to 2 cells along x and y at the same heading (length plus
``w_climb`` times the climb), and a turn in place to a neighbouring heading
(``w_turn`` per rad). Termination: Dijkstra settles every reachable pose; the route is the
cheapest reached goal pose's path, None when none is reached.
"""

from __future__ import annotations

import math

import numpy as np

from ptinto_opt.navigation.goals import half_turn_error
from ptinto_opt.robot.footprint import route_footprint
from ptinto_opt.terrain.ground import Terrain

FINE = 0.05  # [m] the step points' sampling and the admissibility grid
START_FREE = 0.6  # [m] poses this close to the start are admissible (a robot beside a wall)


def _inside(pts: np.ndarray, poly: np.ndarray) -> np.ndarray:
    """Whether points (..., 2) lie in the convex counter-clockwise polygon ``poly``."""
    ok = np.ones(pts.shape[:-1], dtype=bool)
    for a, b in zip(poly, np.roll(poly, -1, axis=0), strict=True):
        ok &= ((b[0] - a[0]) * (pts[..., 1] - a[1]) - (b[1] - a[1]) * (pts[..., 0] - a[0])
               >= -1e-12)
    return ok


class PoseLattice:
    """Admissible poses over a window (x0, x1, y0, y1) [m]: ``free[k]`` on the fine grid
    (points (x0 + FINE a, y0 + FINE b)) for heading k pi / K."""

    def __init__(self, terrain: Terrain, box, params, avoid_rects=(), start=None,
                 avoid_poses=()):
        """``avoid_rects``: rectangles (x0, x1, y0, y1) [m] no part of the footprint may
        touch; ``avoid_poses``: (x0, x1, y0, y1, psi) [m, rad], rectangles the footprint
        may not touch at a heading within one lattice step of psi (modulo a half turn),
        only; ``start``: poses within START_FREE of it are admissible."""
        from scipy.signal import fftconvolve

        self.K = int(params.headings)
        x0 = math.floor(box[0] / params.resolution) * params.resolution
        y0 = math.floor(box[2] / params.resolution) * params.resolution
        self.x0, self.y0 = x0, y0
        na = math.ceil((box[1] - x0) / FINE) + 1
        nb = math.ceil((box[3] - y0) / FINE) + 1
        self.shape = (na, nb)
        self.every = round(params.resolution / FINE)
        gx = x0 + FINE * (np.arange(na + 1) - 0.5)
        gy = y0 + FINE * (np.arange(nb + 1) - 0.5)
        ground = terrain.height_at(*np.meshgrid(gx, gy, indexing="ij"))
        quad = np.stack([ground[:-1, :-1], ground[1:, :-1], ground[:-1, 1:], ground[1:, 1:]])
        steps = np.ptp(quad, axis=0) > params.max_step + 1e-9
        px, py = np.meshgrid(x0 + FINE * np.arange(na), y0 + FINE * np.arange(nb),
                             indexing="ij")
        if terrain.restricted:  # no foot may stand there: untraversable (section 9)
            steps |= terrain.off_foothold(np.stack([px, py], axis=-1), 0.0)
        for rx0, rx1, ry0, ry1 in avoid_rects:
            steps |= (px >= rx0) & (px <= rx1) & (py >= ry0) & (py <= ry1)
        self.ground = 0.25 * quad.sum(axis=0)
        poly = route_footprint(params.footprint_margin)
        reach = float(np.hypot(*poly.T).max())
        m = math.ceil(reach / FINE)
        off = FINE * np.arange(-m, m + 1)
        oa, ob = np.meshgrid(off, off, indexing="ij")
        self.free = np.zeros((self.K, na, nb), dtype=bool)
        near = (np.zeros((na, nb), dtype=bool) if start is None
                else np.hypot(px - start[0], py - start[1]) <= START_FREE)
        for k in range(self.K):
            c, s = math.cos(k * math.pi / self.K), math.sin(k * math.pi / self.K)
            turned = poly @ np.array([[c, s], [-s, c]])
            kern = _inside(np.stack([oa, ob], -1), turned).astype(float)
            here = steps.copy()
            for rx0, rx1, ry0, ry1, psi in avoid_poses:
                if abs(half_turn_error(k * math.pi / self.K, psi)) <= math.pi / self.K + 1e-9:
                    here |= (px >= rx0) & (px <= rx1) & (py >= ry0) & (py <= ry1)
            hit = (fftconvolve(here.astype(float), kern, mode="same") > 0.5
                   if here.any() else np.zeros((na, nb), dtype=bool))
            self.free[k] = ~hit | near

    def index(self, xy) -> tuple[int, int]:
        """The fine grid point nearest ``xy``, clipped."""
        a = min(max(round((xy[0] - self.x0) / FINE), 0), self.shape[0] - 1)
        b = min(max(round((xy[1] - self.y0) / FINE), 0), self.shape[1] - 1)
        return a, b

    def segment_free(self, p, q, k: int) -> bool:
        """Whether every fine sample of the segment p-q is admissible at heading k."""
        n = max(1, math.ceil(math.hypot(q[0] - p[0], q[1] - p[1]) / FINE))
        t = np.linspace(0.0, 1.0, n + 1)[:, None]
        pts = np.asarray(p, dtype=float) + t * (np.asarray(q, dtype=float) - p)
        a = np.clip(np.round((pts[:, 0] - self.x0) / FINE).astype(int), 0, self.shape[0] - 1)
        b = np.clip(np.round((pts[:, 1] - self.y0) / FINE).astype(int), 0, self.shape[1] - 1)
        return bool(self.free[k, a, b].all())

    def heading_index(self, psi: float) -> int:
        return round((psi % math.pi) / (math.pi / self.K)) % self.K


def pose_route(lat: PoseLattice, start, goal, start_heading: float, params
               ) -> tuple[list[np.ndarray], list[float]] | None:
    """The cheapest pose path from ``start`` at ``start_heading`` [rad] to ``goal``, as
    points [m] and the heading [rad] held from each; None when no goal pose is reached."""
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import dijkstra

    e, K = lat.every, lat.K
    free = lat.free[:, ::e, ::e]  # the nodes
    ground = lat.ground[::e, ::e]
    _, nx, ny = free.shape
    node = np.arange(K * nx * ny).reshape(K, nx, ny)
    src, dst, wts = [], [], []
    moves = [(dx, dy) for dx in range(0, 3) for dy in range(-2, 3)
             if math.gcd(dx, dy) == 1 and (dx > 0 or dy > 0)]
    res = params.resolution
    for k in range(K):
        f = lat.free[k]
        for dx, dy in moves:
            a = free[k, max(0, -dx):nx - max(0, dx), max(0, -dy):ny - max(0, dy)]
            b = free[k, max(0, dx):nx + min(0, dx), max(0, dy):ny + min(0, dy)]
            i, j = np.nonzero(a & b)
            i, j = i + max(0, -dx), j + max(0, -dy)
            ok = np.ones(i.size, dtype=bool)
            for t in range(1, e * max(abs(dx), abs(dy))):
                frac = t / (e * max(abs(dx), abs(dy)))
                ok &= f[np.round(e * (i + frac * dx)).astype(int),
                        np.round(e * (j + frac * dy)).astype(int)]
            climb = np.abs(ground[i + dx, j + dy] - ground[i, j])
            src.append(node[k, i, j][ok])
            dst.append(node[k, i + dx, j + dy][ok])
            wts.append((res * math.hypot(dx, dy) + params.w_climb * climb)[ok])
        both = free[k] & free[(k + 1) % K]
        src.append(node[k][both])
        dst.append(node[(k + 1) % K][both])
        wts.append(np.full(int(both.sum()), params.w_turn * math.pi / K))
    n = K * nx * ny
    graph = csr_matrix((np.concatenate(wts) + 1e-9, (np.concatenate(src),
                                                     np.concatenate(dst))), shape=(n, n))
    si = min(max(round((start[0] - lat.x0) / res), 0), nx - 1)
    sj = min(max(round((start[1] - lat.y0) / res), 0), ny - 1)
    source = int(node[lat.heading_index(start_heading), si, sj])
    cost, pred = dijkstra(graph, directed=False, indices=source, return_predecessors=True)
    cx = lat.x0 + res * np.arange(nx)
    cy = lat.y0 + res * np.arange(ny)
    gx, gy = np.meshgrid(cx, cy, indexing="ij")
    if goal.is_line:
        at = gx >= min(goal.x, float(cx.max()))
    else:
        at = np.hypot(gx - goal.x, gy - goal.y) <= max(goal.radius, 1.5 * res)
    targets = node[:, at].ravel()
    targets = targets[np.isfinite(cost[targets])]
    if not targets.size:
        return None
    last = int(targets[np.argmin(cost[targets])])
    chain = [last]
    while chain[-1] != source:
        chain.append(int(pred[chain[-1]]))
    k_, i_, j_ = np.unravel_index(np.array(chain[::-1]), (K, nx, ny))
    pts = [np.array([cx[i], cy[j]]) for i, j in zip(i_, j_, strict=True)]
    return pts, [float(k) * math.pi / K for k in k_]


def pull_tight_poses(lat: PoseLattice, pts: list[np.ndarray], psi: list[float]
                     ) -> tuple[list[np.ndarray], list[float]]:
    """String pulling within each stretch of one heading: from each kept point, the
    furthest later point of the stretch whose segment stays admissible."""
    out_p, out_h = [pts[0]], [psi[0]]
    i = 0
    while i < len(pts) - 1:
        k = lat.heading_index(psi[i])
        j = i + 1
        while (j + 1 < len(pts) and psi[j + 1] == psi[i]
               and lat.segment_free(pts[i], pts[j + 1], k)):
            j += 1
        out_p.append(pts[j])
        out_h.append(psi[j])
        i = j
    return out_p, out_h
