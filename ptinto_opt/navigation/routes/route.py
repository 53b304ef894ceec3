"""A route: a polyline of the body centre's way in the world's xy plane, and how a walker
follows it (progress along it, what remains, the direction to head for)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ptinto_opt.navigation.goals import half_turn_error

DEFAULT_LOOKAHEAD = 1.0  # [m]
_AT = 1e-9  # [m] closer than this to a point is at it


@dataclass(frozen=True)
class Route:
    """The polyline ``points`` (n >= 1, shape (n, 2), world xy [m]) from the start to the
    end; ``length`` [m] is its length; ``lookahead`` [m] the default of
    :meth:`direction`. ``points`` is stored read-only."""

    points: np.ndarray
    lookahead: float = DEFAULT_LOOKAHEAD
    headings: np.ndarray | None = None
    length: float = field(init=False)

    def __post_init__(self) -> None:
        pts = np.array(self.points, dtype=float).reshape(-1, 2)
        if not len(pts) or not np.isfinite(pts).all():
            raise ValueError("a route needs at least one finite point")
        pts.setflags(write=False)
        object.__setattr__(self, "points", pts)
        if self.headings is not None:
            psi = np.array(self.headings, dtype=float).reshape(-1)
            if psi.shape != (len(pts),):
                raise ValueError("a route's headings need one per point")
            psi.setflags(write=False)
            object.__setattr__(self, "headings", psi)
        object.__setattr__(self, "length", float(self._cumulative[-1]))

    @property
    def _cumulative(self) -> np.ndarray:
        """Arc length [m] at each point, from 0."""
        seg = np.hypot(*np.diff(self.points, axis=0).T) if len(self.points) > 1 else []
        return np.concatenate([[0.0], np.cumsum(seg)])

    def _project(self, xy) -> tuple[float, np.ndarray]:
        """(arc length, point) of the point of the route nearest ``xy`` (on a tie, the
        earliest)."""
        p = np.asarray(xy, dtype=float)[:2]
        pts, cum = self.points, self._cumulative
        if len(pts) == 1:
            return 0.0, pts[0]
        a, d = pts[:-1], np.diff(pts, axis=0)
        dd = np.einsum("ij,ij->i", d, d)
        t = np.where(dd > 0, np.einsum("ij,ij->i", p - a, d) / np.where(dd > 0, dd, 1.0), 0.0)
        t = np.clip(t, 0.0, 1.0)
        near = a + t[:, None] * d
        k = int(np.argmin(np.hypot(*(near - p).T)))
        return float(cum[k] + t[k] * np.sqrt(dd[k])), near[k]

    def point_at(self, s: float) -> np.ndarray:
        """The route's point at arc length ``s`` [m] (clamped to [0, length])."""
        cum = self._cumulative
        s = min(max(float(s), 0.0), self.length)
        k = min(int(np.searchsorted(cum, s, side="right")) - 1, len(self.points) - 2)
        if k < 0:
            return self.points[0].copy()
        span = cum[k + 1] - cum[k]
        t = 0.0 if span <= 0 else (s - cum[k]) / span
        return self.points[k] + t * (self.points[k + 1] - self.points[k])

    def heading_at(self, s: float) -> float | None:
        """The heading [rad, modulo pi] the route holds at arc length ``s`` [m] (after
        every turn made at that point); None for a route without headings."""
        if self.headings is None:
            return None
        cum = self._cumulative
        k = int(np.searchsorted(cum, min(max(float(s), 0.0), self.length) + 1e-9,
                                side="right")) - 1
        return float(self.headings[max(k, 0)])

    def pivots(self, tol: float = 0.0) -> tuple[tuple[float, float, float], ...]:
        """(arc length [m], heading before, heading after [rad]) of each point where the
        route turns in place by more than ``tol`` [rad], modulo a half turn (a run of
        points less than 1 mm apart: a pose route changes heading only so), in order;
        none without headings."""
        if self.headings is None or len(self.points) < 2:
            return ()
        cum = self._cumulative
        seg = np.diff(cum)
        out, k = [], 0
        while k < len(seg):
            j = k
            while j < len(seg) and seg[j] <= 1e-3:
                j += 1
            if j > k:
                before = float(self.headings[max(k - 1, 0)])
                after = float(self.headings[j])
                if abs(half_turn_error(after, before)) > tol:
                    out.append((float(cum[k]), before, after))
            k = j + 1
        return tuple(out)

    def progress(self, xy) -> float:
        """Arc length [m] of the projection of ``xy`` onto the route (its nearest point)."""
        return self._project(xy)[0]

    def remaining(self, xy) -> float:
        """``length - progress(xy)`` [m]: the route still ahead of ``xy``'s projection (the
        distance of ``xy`` from the route is not added)."""
        return self.length - self.progress(xy)

    def direction(self, xy, lookahead: float | None = None) -> np.ndarray:
        """Unit 2-vector from ``xy`` toward the route's point ``lookahead`` [m] (default
        :attr:`lookahead`) beyond ``xy``'s projection; near the end, toward the end point;
        the zero vector at the end point."""
        la = self.lookahead if lookahead is None else float(lookahead)
        p = np.asarray(xy, dtype=float)[:2]
        target = self.point_at(self.progress(p) + la)
        v = target - p
        n = float(np.hypot(*v))
        if n <= _AT:
            v = self.points[-1] - p
            n = float(np.hypot(*v))
        return np.zeros(2) if n <= _AT else v / n

    def is_straight_x(self, tol: float = 1e-6) -> bool:
        """True when the route is one segment along +x with |dy| <= ``tol`` [m] (a planner
        then keeps its straight walk)."""
        if len(self.points) != 2:
            return False
        dx, dy = self.points[1] - self.points[0]
        return bool(dx > 0 and abs(dy) <= tol)

    def to_list(self) -> list[list[float]]:
        """The points as [[x, y], ...] [m], for JSON."""
        return [[float(x), float(y)] for x, y in self.points]


def pull_tight(n: int, may_skip) -> list[int]:
    """String pulling of a path of ``n`` points: the indices kept when, from each kept
    point i, the path jumps to a furthest j with ``may_skip(i, j)`` (True for j = i + 1
    is assumed), found by doubling the jump and then halving it (O(log n) tests a jump)."""
    keep, i = [0], 0
    while i < n - 1:
        good, bad, step = i + 1, None, 1
        while good < n - 1:
            j = min(good + step, n - 1)
            if not may_skip(i, j):
                bad = j
                break
            good, step = j, 2 * step
        while bad is not None and bad - good > 1:
            mid = (good + bad) // 2
            good, bad = (mid, bad) if may_skip(i, mid) else (good, mid)
        keep.append(good)
        i = good
    return keep
