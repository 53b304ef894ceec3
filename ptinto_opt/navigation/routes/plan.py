"""The route: the straight way where the robot's footprint fits along it, else the
cheapest path over the body's poses (:mod:`.poses`), else a shortest path over the cells
the body centre may cross keeping a clearance (scipy.sparse.csgraph), smoothed into a few
straight segments (docs/routes.md)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ptinto_opt.errors import NoRoute, StartError
from ptinto_opt.navigation.goals import Goal
from ptinto_opt.navigation.routes.blocking import blocking_region
from ptinto_opt.navigation.routes.lattice import Lattice, Rect, build_lattice, window
from ptinto_opt.navigation.routes.poses import (
    PoseLattice,
    pose_route,
    pull_tight_poses,
)
from ptinto_opt.navigation.routes.route import DEFAULT_LOOKAHEAD, Route, pull_tight
from ptinto_opt.terrain.ground import Terrain, check_coordinates

MAX_CELLS = 250_000  # a larger window is planned on coarser cells
_REACH = 3  # moves of up to 3 cells along x and y (32 directions)


@dataclass(frozen=True)
class RouteParams:
    """How a route is planned.

    Attributes:
        resolution: cell side [m].
        margin: how far beyond the grid (and the start and goal) the plane Z = 0 is
            modelled [m].
        max_step: the largest height difference between neighbouring ground the route
            crosses [m].
        clearance: the least distance of the body centre from any untraversable step [m].
        w_climb: extra cost per metre of height climbed or descended [m/m].
        lookahead: the route's default lookahead for :meth:`Route.direction` [m].
        footprint_margin: how far the route keeps the robot's rest footprint (body,
            knees, feet) from every untraversable step [m].
        headings: how many headings over [0, pi) the pose lattice has.
        w_turn: the cost of turning in place [m/rad].
    """

    resolution: float = 0.25
    margin: float = 4.0
    max_step: float = 0.30
    clearance: float = 1.2
    w_climb: float = 2.0
    lookahead: float = DEFAULT_LOOKAHEAD
    footprint_margin: float = 0.10
    headings: int = 8
    w_turn: float = 1.0

    def __post_init__(self) -> None:
        if not (isinstance(self.headings, int) and 1 <= self.headings <= 64):
            raise ValueError(f"RouteParams.headings = {self.headings!r} must be 1-64")
        for name in ("resolution", "margin", "max_step", "clearance", "w_climb",
                     "lookahead", "footprint_margin", "w_turn"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0.0):
                raise ValueError(f"RouteParams.{name} = {v!r} must be finite and >= 0")
        if self.resolution <= 0.0:
            raise ValueError("RouteParams.resolution must be positive")


def _moves() -> list[tuple[int, int]]:
    """Half of the primitive moves with |dx|, |dy| <= _REACH (the other half reversed)."""
    return [(dx, dy) for dx in range(0, _REACH + 1) for dy in range(-_REACH, _REACH + 1)
            if math.gcd(dx, dy) == 1 and (dx > 0 or dy > 0)]


def _graph(lat: Lattice, w_climb: float):
    """The undirected graph of moves between free cells (csr, nx * ny nodes)."""
    from scipy.sparse import csr_matrix

    nx, ny = lat.shape
    free = lat.free
    src, dst, wts = [], [], []
    for dx, dy in _moves():
        a = free[max(0, -dx):nx - max(0, dx), max(0, -dy):ny - max(0, dy)]
        b = free[max(0, dx):nx + min(0, dx), max(0, dy):ny + min(0, dy)]
        i, j = np.nonzero(a & b)
        i, j = i + max(0, -dx), j + max(0, -dy)
        if not i.size:
            continue
        m = max(abs(dx), abs(dy))
        ok = np.ones(i.size, dtype=bool)
        heights = [lat.ground[i, j]]
        for k in range(1, 2 * m):
            t = k / (2 * m)
            pts = lat.centres(i + t * dx, j + t * dy)
            ok &= lat.dist_at(pts) >= lat.clearance - 1e-6
            ci, cj = lat.cell_of(pts)
            ok &= ~lat.blocked[ci, cj]
            heights.append(lat.ground[ci, cj])
        heights.append(lat.ground[i + dx, j + dy])
        climb = np.abs(np.diff(np.array(heights), axis=0)).sum(axis=0)
        w = lat.res * math.hypot(dx, dy) + w_climb * climb
        src.append((i * ny + j)[ok])
        dst.append(((i + dx) * ny + j + dy)[ok])
        wts.append(w[ok])
    n = nx * ny
    if not src:
        return csr_matrix((n, n))
    return csr_matrix((np.concatenate(wts), (np.concatenate(src), np.concatenate(dst))),
                      shape=(n, n))


def _escape(lat: Lattice, cell: tuple[int, int]) -> list[tuple[int, int]] | None:
    """Cells from ``cell`` up the distance field to the first free one (a start within
    the clearance of a step walks away from it first); None at a dead end."""
    nx, ny = lat.shape
    d = lat.dist[1::2, 1::2]
    path = [cell]
    while not lat.free[path[-1]]:
        i, j = path[-1]
        best = None
        for di in (-1, 0, 1):
            for dj in (-1, 0, 1):
                a, b = i + di, j + dj
                if (0 <= a < nx and 0 <= b < ny and not lat.blocked[a, b]
                        and d[a, b] > d[path[-1]] + 1e-9
                        and (best is None or d[a, b] > d[best])):
                    best = (a, b)
        if best is None:
            return None
        path.append(best)
    return path


def _smooth(lat: Lattice, pts: list[np.ndarray], w_climb: float, relax
            ) -> list[np.ndarray]:
    """String pulling: from each kept point, the furthest later point the segment to
    which keeps the clearance (``relax``: Lattice.segment_clear) and costs no more than
    the path it replaces."""
    if len(pts) <= 2:
        return pts
    seg = [lat.segment_cost(a, b, w_climb) for a, b in zip(pts[:-1], pts[1:], strict=True)]
    cum = np.concatenate([[0.0], np.cumsum(seg)])

    def may_skip(i: int, j: int) -> bool:
        return (lat.segment_clear(pts[i], pts[j], relax)
                and lat.segment_cost(pts[i], pts[j], w_climb) <= cum[j] - cum[i] + 1e-9)

    return [pts[k] for k in pull_tight(len(pts), may_skip)]


def _cut_at_line(pts: list[np.ndarray], x: float) -> list[np.ndarray]:
    """The polyline up to where it first reaches x."""
    for k in range(1, len(pts)):
        if pts[k][0] >= x:
            a, b = pts[k - 1], pts[k]
            t = 0.0 if b[0] == a[0] else (x - a[0]) / (b[0] - a[0])
            return [*pts[:k], a + min(max(t, 0.0), 1.0) * (b - a)]
    return pts


def _frame(terrain: Terrain, ends: list[np.ndarray], avoid: tuple[Rect, ...],
           line_x: float | None, p: RouteParams) -> tuple[tuple, float]:
    """The window (x0, x1, y0, y1) [m] and the cell side of a plan: the grid, the start,
    the goal and ``avoid`` with the margin around them; where that holds over MAX_CELLS
    cells, the grid alone (the ends are then reached from its border); where even that
    does, on coarser cells."""
    margin = max(p.margin, p.clearance + 2 * p.resolution)
    x_max = None if line_x is None else line_x + 2 * p.resolution
    corners = [q for r in avoid for q in ((r[0], r[2]), (r[1], r[3]))]
    box = window(terrain, [*ends, *corners], margin, x_max)
    if (box[1] - box[0]) * (box[3] - box[2]) > MAX_CELLS * p.resolution ** 2:
        box = window(terrain, [], margin, x_max)
    area = (box[1] - box[0]) * (box[3] - box[2])
    return box, max(p.resolution, math.sqrt(area / MAX_CELLS))


def _clamp(xy: np.ndarray, box) -> np.ndarray:
    """The point of the window ``box`` nearest ``xy``."""
    return np.array([min(max(xy[0], box[0]), box[1]), min(max(xy[1], box[2]), box[3])])


def plan_route(terrain: Terrain, start_xy, goal: Goal, *, avoid: tuple[Rect, ...] = (),
               params: RouteParams = RouteParams(), start_heading: float = 0.0,
               avoid_poses: tuple[tuple[float, ...], ...] = ()) -> Route:
    """The route of the body from ``start_xy`` [m] turned to ``start_heading`` [rad] to
    ``goal`` over ``terrain``.

    Where the robot's footprint at the start heading fits all along the straight way,
    it is the straight segment (climbable ground is the walker's business). Else it is
    the cheapest path over the poses (x, y, psi) where the footprint holds no step
    higher than ``params.max_step`` and no point of a rectangle (x0, x1, y0, y1) [m] of
    ``avoid``, nor, at a heading within one lattice step of its psi, of a rectangle of
    ``avoid_poses`` (x0, x1, y0, y1, psi) [m, rad] (where a run was blocked at that
    heading: it may pass there turned); the route's ``headings`` say where it turns.
    Where no pose path exists, the body centre's route keeping ``params.clearance`` and
    out of every rectangle is tried.
    NoRoute when no way exists, naming the region that closes it off.
    """
    from scipy.sparse.csgraph import dijkstra

    start = np.array(check_coordinates(start_xy, "start", StartError))
    p = params
    avoid = tuple(tuple(float(v) for v in r) for r in avoid)
    avoid_poses = tuple(tuple(float(v) for v in r) for r in avoid_poses)
    rects = avoid + tuple(r[:4] for r in avoid_poses)  # without headings: at every one
    line = goal.is_line
    if line and start[0] >= goal.x:
        return Route(np.array([start, start]), p.lookahead)
    end = np.array([goal.x, start[1]]) if line else goal.point
    box, res = _frame(terrain, [start, end], rects, goal.x if line else None, p)
    lat = build_lattice(terrain, box, res, p.max_step, p.clearance, rects)
    relax = (start, float(lat.dist_at(start)))
    if not lat.marked.any():  # nothing untraversable: the straight way
        return Route(np.array([start, end]), p.lookahead)
    poses = PoseLattice(terrain, box, p, avoid, start, avoid_poses)
    k0 = poses.heading_index(start_heading)
    if poses.segment_free(start, end, k0):
        return Route(np.array([start, end]), p.lookahead)
    found = pose_route(poses, start, goal, start_heading, p)
    if found is not None:
        pts, psi = pull_tight_poses(poses, *found)
        if np.hypot(*(pts[0] - start)) > 1e-9:  # from the exact start (or beyond the window)
            pts, psi = [start, *pts], [psi[0], *psi]
        if not line:
            pts, psi = [*pts, end], [*psi, psi[-1]]
        else:
            pts = _cut_at_line(pts, goal.x)
            psi = psi[:len(pts)]
        return Route(np.array(pts), p.lookahead, np.array(psi))
    # A start or goal beyond the window: planned from the window's nearest point, which
    # the straight way outside reaches (no step lies beyond the margin).
    s_in, e_in = _clamp(start, box), _clamp(end, box)
    where = f"{terrain.name}: no route from ({start[0]:.3f} m, {start[1]:.3f} m) to " \
            f"{goal.describe()}"
    first = tuple(int(v) for v in lat.cell_of(s_in))
    chain = _escape(lat, first)
    if chain is None:
        raise NoRoute(f"{where}: the start is closed in by "
                      + blocking_region(terrain, lat, _near(lat, s_in), rects, p))
    nx, ny = lat.shape
    graph = _graph(lat, p.w_climb)
    source = chain[-1][0] * ny + chain[-1][1]
    cost, pred = dijkstra(graph, directed=False, indices=source, return_predecessors=True)
    centres = lat.centres(*np.divmod(np.arange(nx * ny), ny))
    if line:
        edge = min(goal.x, float(centres[:, 0].max()))
        targets = np.flatnonzero(lat.free.ravel() & (centres[:, 0] >= edge))
        finish = None
    else:
        clear = lat.dist_at(e_in) >= p.clearance - 1e-6
        reach = max(goal.radius, 1.5 * lat.res) if clear else goal.radius
        near = np.hypot(*(centres - e_in).T)
        targets = np.flatnonzero(lat.free.ravel() & (near <= reach))
        if not targets.size:
            raise NoRoute(f"{where}: the goal point is within {p.clearance:g} m of an "
                          "untraversable step: " + blocking_region(
                              terrain, lat, _near(lat, e_in), rects, p))
        finish = e_in if clear else None
    reached = targets[np.isfinite(cost[targets])]
    if not reached.size:
        side, cells = _closed_side(graph, source, targets, line)
        raise NoRoute(f"{where}: the {side} is closed in by "
                      + blocking_region(terrain, lat, cells, rects, p))
    if line:
        target = int(reached[np.argmin(cost[reached])])
    else:
        target = int(reached[np.lexsort((cost[reached], near[reached]))[0]])
        finish = centres[target] if finish is None else finish
    nodes = [target]
    while nodes[-1] != source:
        nodes.append(int(pred[nodes[-1]]))
    pts = [start, *lat.centres(*np.array(chain[:-1]).T.reshape(2, -1)),
           *centres[nodes[::-1]]]
    if finish is not None:
        pts += [finish] if np.array_equal(e_in, end) else [finish, end]
    if not np.array_equal(s_in, start):
        pts.insert(1, s_in)
    if line and pts[-1][0] < goal.x:  # beyond the window: straight on along +x
        pts.append(np.array([goal.x, pts[-1][1]]))
    pts = [q for k, q in enumerate(pts) if k == 0 or np.hypot(*(q - pts[k - 1])) > 1e-12]
    pts = _smooth(lat, pts, p.w_climb, relax)
    if line:
        pts = _cut_at_line(pts, goal.x)
    return Route(np.array(pts), p.lookahead)


def _near(lat: Lattice, xy) -> np.ndarray:
    """Flat indices of the cells within the clearance (and a cell) of ``xy``."""
    nx, ny = lat.shape
    centres = lat.centres(*np.divmod(np.arange(nx * ny), ny))
    return np.flatnonzero(np.hypot(*(centres - xy).T) <= lat.clearance + lat.res)


def _closed_side(graph, source: int, targets: np.ndarray, line: bool
                 ) -> tuple[str, np.ndarray]:
    """Which side is closed in ("start" or "goal") and the cells of its component."""
    from scipy.sparse.csgraph import connected_components

    _, labels = connected_components(graph, directed=False)
    mine = np.flatnonzero(labels == labels[source])
    if line:
        return "start", mine
    theirs = np.flatnonzero(labels == labels[targets[0]])
    return ("start", mine) if mine.size <= theirs.size else ("goal", theirs)
