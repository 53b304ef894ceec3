"""Landing candidates: which block tops the swing feet may land on, and what each demands;
and the obstacle boxes the legs' tibias stay out of.

A candidate set names one flat block top per swing foot (never a block without a
foothold, nor one outside a survey), with the box its centre may use
(the top shrunk by the edge margin and the footprint) and the least swing height that
clears the blocks its footprint sweeps over. The first set is the blocks under the
free-landing optimum; then one foot moved a block, then all feet back. "Ahead" is the
pace's direction (+x unless a direction is given), rounded to one of eight grid directions
where whole blocks are counted.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np

from ptinto_opt.planners.optimiser.params import Limits, PaceParams
from ptinto_opt.planners.optimiser.setting import Landing, Obstacle
from ptinto_opt.robot.geometry import PTINTO
from ptinto_opt.terrain.ground import BLOCK, Terrain, block_index, flat_top

# Where rough_ahead looks, relative to the body: 1 m behind to 2 m ahead, +-1.25 m [m].
_AHEAD = np.meshgrid(np.arange(-1.0, 2.01, 0.25), np.arange(-1.25, 1.26, 0.25))
_AROUND = np.meshgrid(np.arange(-2.0, 2.01, 0.25), np.arange(-2.0, 2.01, 0.25))  # no direction
PLUS_X = (1.0, 0.0)
IN_PLACE = 0.5  # [m] how far a swing foot may land from its lift-off point in place


def grid_direction(d) -> tuple[int, int]:
    """``d`` rounded to the nearest of the eight grid directions; (0, 0) for no direction."""
    if d[0] == 0.0 and d[1] == 0.0:
        return (0, 0)
    k = round(np.arctan2(d[1], d[0]) / (np.pi / 4))
    return (round(np.cos(k * np.pi / 4)), round(np.sin(k * np.pi / 4)))


def box_along(origin, d, back: float, front: float, side: float
              ) -> tuple[float, float, float, float]:
    """The world box (x0, x1, y0, y1) holding the points ``origin + a d + c n`` for a in
    [-back, front] and c in [-side, side] (n: ``d`` turned left); for no direction, the
    square of half side max(front, side)."""
    x, y = float(origin[0]), float(origin[1])
    if d[0] == 0.0 and d[1] == 0.0:
        r = max(front, side)
        return (x - r, x + r, y - r, y + r)
    xs = [x + a * d[0] - c * d[1] for a in (-back, front) for c in (-side, side)]
    ys = [y + a * d[1] + c * d[0] for a in (-back, front) for c in (-side, side)]
    return (min(xs), max(xs), min(ys), max(ys))
# How far from its leg's feet an obstacle box is kept [m]: a tibia (1.43 m) stays within its
# length of its foot, and a look-ahead foot within max_look_advance (1.5 m) of where it is;
# clipping the flat tops there keeps the boxes the problem sees small (exactly as sound).
_OBSTACLE_WINDOW = 3.0
_BELOW = 1.0  # [m] how far an obstacle box reaches below the leg's lowest foot


def landing_reach(params: PaceParams, geo=PTINTO) -> float:
    """How far from its block a foot landing on it may stand [m]: the swing reach
    ``params.max_reach_x`` (how far ahead of its lift-off point a swing foot may land)
    plus the leg's length (femur and tibia: no foot spreads further than that from its
    hip), 3.63 m for PTinto's default pace. A landing's flat top grows along y as far as
    the ground in the rows around its block that hold twice this reach allows
    (:func:`~ptinto_opt.terrain.grid.flat_top`): ground farther ahead or behind in its
    strip does not cut it.

    Args:
        params: the pace parameters (``max_reach_x`` [m]).
        geo: the robot (``femur`` and ``tibia`` [m]).

    Returns:
        The flat tops' reach [m].
    """
    return float(params.max_reach_x + geo.femur + geo.tibia)


class LandingChooser:
    """Landing candidates on one terrain (it caches the flat tops it looks up)."""

    def __init__(self, terrain: Terrain, params: PaceParams, limits: Limits | None = None,
                 obstacle_slots: int = 0):
        self.terrain = terrain
        self.params = params
        self.limits = limits or Limits()
        self.obstacle_slots = obstacle_slots
        self._tops: dict[tuple[int, int], tuple[float, ...]] = {}  # flat_top per block
        self.flat_reach = landing_reach(params)
        self._highest = float(terrain.heights.max(initial=0.0))  # the plane outside is 0
        geo = PTINTO
        # The tibia leans from the vertical by |A3 - A2| <= 30 deg (Table I) in the leg
        # plane, and the leg plane with the body by at most its tilt.
        lean = float(max(geo.angle_max[2] - geo.angle_min[1], geo.angle_max[1]
                         - geo.angle_min[2]))
        tilt = float(np.arccos(np.cos(self.limits.max_tilt) ** 2))
        self._reach = np.tan(min(lean + tilt, 1.5))  # the most [m/m] it reaches sideways
        self._typical = np.tan(lean)  # the ranking's (a level body)

    def rough_ahead(self, body: np.ndarray, feet: np.ndarray, d=PLUS_X) -> bool:
        """Whether blocks of different heights lie around and up to 2 m ahead of ``body``
        along ``d`` (no direction: within 2 m), or the ``feet`` (world, (6, 3)) stand at
        different heights (after a step: the ground ahead may look flat while the posture
        still has to recover).

        Rough ground ahead asks for more reserve: a larger weight on mid-range angles
        (the robot keeps the reach it will need there) and a higher least swing lift.
        """
        if np.ptp(feet[:, 2]) > 1e-9:
            return True
        if d[0] == 0.0 and d[1] == 0.0:
            h = self.terrain.height_at(body[0] + _AROUND[0], body[1] + _AROUND[1])
        else:
            a, c = _AHEAD
            h = self.terrain.height_at(body[0] + a * d[0] - c * d[1],
                                       body[1] + a * d[1] + c * d[0])
        return bool(np.ptp(h) > 1e-9)

    def rough_next(self, body: np.ndarray, feet: np.ndarray, d=PLUS_X) -> bool:
        """Whether the pace after this one may find rough ground ahead where this one
        does not look: :meth:`rough_ahead` from the body moved ``max_reach_x`` further
        along ``d``. Where either is True, this pace's look-ahead demands the rough least
        lift, the lift that pace will demand of the feet this one lands.

        Args:
            body: this pace's start body centre [m], (3,).
            feet: this pace's start feet (world) [m], (6, 3).
            d: the pace's direction (a unit vector; none: (0, 0), the pace's own view).

        Returns:
            :meth:`rough_ahead` from the body moved ``max_reach_x`` [m] along ``d``.
        """
        shift = self.params.max_reach_x
        ahead = np.array([body[0] + shift * d[0], body[1] + shift * d[1], body[2]])
        return self.rough_ahead(ahead, feet, d)

    def min_lift(self, rough: bool) -> float:
        return self.params.min_lift_rough if rough else self.params.min_lift

    def w_mid(self, rough: bool) -> float:
        return self.params.w_mid_rough if rough else self.params.w_mid

    def landing(self, foot: np.ndarray, block: tuple[int, int], rough: bool) -> Landing:
        p, hw = self.params, PTINTO.foot_half_width
        x0, x1, y0, y1, top = self.flat(block)
        m = p.landing_edge_margin + hw
        box = (x0 + m, x1 - m, y0 + m, y1 - m)
        sweep = self.terrain.max_height_in(min(foot[0], box[0]) - hw, box[1] + hw,
                                           min(foot[1], box[2]) - hw,
                                           max(foot[1], box[3]) + hw)
        return Landing(block, box, top, max(foot[2] + self.min_lift(rough),
                                            sweep + p.clearance))

    def reach_box(self, foot: np.ndarray, d=PLUS_X) -> tuple[float, float, float, float]:
        """Where a swing foot may land at all, from its lift-off point, on a pace along
        ``d`` [m]."""
        p = self.params
        if d[0] == 0.0 and d[1] == 0.0:
            return box_along(foot, d, IN_PLACE, IN_PLACE, IN_PLACE)
        return box_along(foot, d, p.max_reach_back, p.max_reach_x, p.max_reach_y)

    def free_landing(self, foot: np.ndarray, rough: bool, d=PLUS_X) -> Landing:
        """The free-landing solve's "candidate": anywhere in reach, at the lift-off height."""
        hw = PTINTO.foot_half_width
        box = self.reach_box(foot, d)
        sweep = self.terrain.max_height_in(box[0] - hw, box[1] + hw, box[2] - hw, box[3] + hw)
        if sweep - foot[2] > self.params.max_clear_height:
            # No swing clears it (a wall to walk round): the candidates fail on it, and
            # the free solve still says where the foot wants to go.
            sweep = float(foot[2])
        return Landing((-1, -1), box, float(foot[2]),
                       max(foot[2] + self.min_lift(rough), sweep + self.params.clearance))

    def look_lift(self, foot: np.ndarray, rough: bool, d=PLUS_X,
                  cap: float | None = None) -> float:
        """Lift the look-ahead demands of a foot that swings next pace [m]: enough to
        clear the blocks within ``look_reach_x`` ahead of it along ``d``, at most ``cap``
        (default ``max_look_lift``)."""
        p, hw = self.params, PTINTO.foot_half_width
        ex, ey = foot[0] + p.look_reach_x * d[0], foot[1] + p.look_reach_x * d[1]
        ahead = self.terrain.max_height_in(min(foot[0] - hw, ex), max(foot[0] + hw, ex),
                                           min(foot[1] - hw, ey), max(foot[1] + hw, ey))
        # Capped: a block no leg can clear is for the candidates to fail on, not a
        # reason to make every plan before it infeasible.
        cap = p.max_look_lift if cap is None else cap
        return min(max(self.min_lift(rough), ahead + p.clearance - foot[2]), cap)

    def flat(self, block: tuple[int, int]) -> tuple[float, ...]:
        if block not in self._tops:
            self._tops[block] = flat_top(self.terrain, *block, self.flat_reach)
        return self._tops[block]

    def obstacles(self, feet: np.ndarray, swing: tuple[int, ...],
                  landings: tuple[Landing, ...] | list[Landing]) -> tuple[Obstacle, ...]:
        """The obstacle boxes of one solve (at most ``obstacle_slots``), for every leg the
        flat tops of the blocks whose top lies more than ``obstacle_rise`` above the
        leg's lowest foot height z of the pace and that its tibia can reach below that
        top at its largest lean (from a stance foot; from a swing foot's lift-off point or
        anywhere in its landing box within reach); those a tibia at Table I's largest
        lean reaches furthest into first."""
        if not self.obstacle_slots:
            return ()
        highest = self._highest
        land = dict(zip(swing, landings, strict=True))
        found: dict[Obstacle, float] = {}
        for j in range(6):
            f = feet[j]
            x0, x1, y0, y1 = f[0], f[0], f[1], f[1]
            z = float(f[2])
            if j in land:
                ld, reach = land[j], self.reach_box(f)
                x0, x1 = min(x0, max(ld.box[0], reach[0])), max(x1, min(ld.box[1], reach[1]))
                y0, y1 = min(y0, max(ld.box[2], reach[2])), max(y1, min(ld.box[3], reach[3]))
                z = min(z, ld.top)
            if highest - z > self.limits.obstacle_rise:
                found.update(self._leg_obstacles(j, (x0, x1, y0, y1), z, highest))
        best = sorted(found, key=lambda o: -found[o])[:self.obstacle_slots]
        return tuple(best)

    def _leg_obstacles(self, leg: int, region: tuple[float, ...], z: float, highest: float
                       ) -> dict[Obstacle, float]:
        """Leg ``leg``'s obstacle boxes around ``region`` (x0, x1, y0, y1) from the height
        z, with how far a tibia at Table I's lean reaches into each [m]."""
        x0, x1, y0, y1 = region
        far = (highest - z) * self._reach
        i = np.arange(int(block_index(x0 - far)), int(block_index(x1 + far)) + 1)
        j = np.arange(int(block_index(y0 - far)), int(block_index(y1 + far)) + 1)
        ii, jj = (a.ravel() for a in np.meshgrid(i, j, indexing="ij"))
        top = self.terrain.height_at((ii + 0.5) * BLOCK, (jj + 0.5) * BLOCK)
        gap = np.hypot(np.maximum(np.maximum(ii * BLOCK - x1, x0 - (ii + 1) * BLOCK), 0.0),
                       np.maximum(np.maximum(jj * BLOCK - y1, y0 - (jj + 1) * BLOCK), 0.0))
        near = (top > z + self.limits.obstacle_rise) & (gap < (top - z) * self._reach)
        out: dict[Obstacle, float] = {}
        w = _OBSTACLE_WINDOW
        for bi, bj, t in zip(ii[near], jj[near], top[near], strict=True):
            bx0, bx1, by0, by1, _ = self.flat((int(bi), int(bj)))
            rect = (max(bx0, x0 - w), min(bx1, x1 + w), max(by0, y0 - w), min(by1, y1 + w))
            d = np.hypot(max(rect[0] - x1, x0 - rect[1], 0.0),
                         max(rect[2] - y1, y0 - rect[3], 0.0))
            out[Obstacle(leg, rect, float(t), z - _BELOW)] = float((t - z) * self._typical
                                                                   - d)
        return out

    def candidates(self, feet: np.ndarray, swing: tuple[int, ...], free: np.ndarray,
                   rough: bool, d=PLUS_X) -> Iterator[list[Landing]]:
        """Candidate landing sets: the blocks under the free optimum first, then one foot
        moved one block back, sideways or ahead (or two back), then all feet k back, on a
        pace along ``d`` (none: "back" is -x). No block lies behind the foot's lift-off
        block along ``d``.

        Lazy: a pace usually takes the first set, so the others are never looked at."""
        base = []
        for i in range(len(swing)):
            bx, by = (int(v) for v in block_index(free[2 * i:2 * i + 2]))
            base.append((bx, by))
        cx, cy = grid_direction(d)
        lift = [tuple(int(v) for v in block_index(feet[j, :2])) for j in swing]
        ax, ay = (cx, cy) if (cx, cy) != (0, 0) else (1, 0)
        sets: list[list[tuple[int, int]]] = [base]
        # back, right, left, ahead, two back ((-1, 0), (0, -1), (0, 1), (1, 0), (-2, 0)
        # along +x)
        for di, dj in ((-ax, -ay), (ay, -ax), (-ay, ax), (ax, ay), (-2 * ax, -2 * ay)):
            for i in range(len(swing)):
                alt = list(base)
                alt[i] = (base[i][0] + di, base[i][1] + dj)
                sets.append(alt)
        for k in range(1, 4):
            sets.append([(b[0] - k * ax, b[1] - k * ay) for b in base])

        def not_behind(b: tuple[int, int], lb: tuple[int, int]) -> tuple[int, int]:
            i = max(b[0], lb[0]) if cx > 0 else min(b[0], lb[0]) if cx < 0 else b[0]
            j = max(b[1], lb[1]) if cy > 0 else min(b[1], lb[1]) if cy < 0 else b[1]
            return (i, j)

        seen: set = set()
        for s in sets:
            if len(seen) >= self.params.max_candidates:
                return
            s = [not_behind(b, lb) for b, lb in zip(s, lift, strict=True)]
            if self.terrain.restricted and not all(self.terrain.holds_foot(*b) for b in s):
                continue  # a block without a foothold, or beyond a survey's edge
            cand = [self.landing(feet[j], b, rough) for b, j in zip(s, swing, strict=True)]
            key = tuple(ld.box for ld in cand)  # blocks of one flat top: one candidate
            if key not in seen and all(ld.box[0] < ld.box[1] and ld.box[2] < ld.box[3]
                                       for ld in cand):
                seen.add(key)
                yield cand
