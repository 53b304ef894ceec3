"""Courses: how a run's goal (and its route, where there is one) steers each pace.

A course scores a pace state by its progress [m] (the search's priority), says when the
goal is reached, and gives the next pace its :class:`~.setting.Intent`: a line goal along
+x walks straight ahead (the plain paces); a point goal or a route walks toward the next
point of the way, and turns to a goal heading near the end (docs/navigation.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ptinto_opt.input_limits import shown
from ptinto_opt.navigation.goals import Goal, half_turn_error, wrap_angle
from ptinto_opt.navigation.routes import Route
from ptinto_opt.planners.optimiser.densify import Knot
from ptinto_opt.planners.optimiser.setting import STRAIGHT, TURN_RADIUS, Intent
from ptinto_opt.planners.paces import exhausted_reason, reached_reason

NEAR = 1.2  # [m] within this of a goal point, a pace may not overshoot it
TURN_NEAR = 0.8  # [m] within this of a goal point with a heading, paces turn toward it
BOX_SLACK = 0.1  # [m] how far past the goal point a pace may end, per axis
TURN_AHEAD = 0.75  # [m] paces turn toward the route's heading this far ahead of them
HEADING_TOL = math.radians(4.0)  # [rad] a route heading this close is held already
# [m] within this of a point where the route turns in place (a pivot), paces turn there
PIVOT_NEAR = 0.1


def heading_of(knot: Knot) -> float:
    """The heading of a pace state [rad], continuous with its yaw."""
    return float(knot.yaw)


@dataclass(frozen=True)
class LineCourse:
    """A line goal x >= ``goal_x`` walked straight along +x (today's walk)."""

    goal_x: float

    def progress(self, knot: Knot) -> float:
        return float(knot.body[0])

    def reached(self, knot: Knot) -> bool:
        return float(knot.body[0]) >= self.goal_x

    def intent(self, knot: Knot) -> Intent:
        return STRAIGHT

    def reached_reason(self, knot: Knot, pace: int | None) -> str:
        return reached_reason(float(knot.body[0]), self.goal_x, pace)

    def exhausted_reason(self, max_paces: int, knot: Knot) -> str:
        return exhausted_reason(max_paces, float(knot.body[0]), self.goal_x)

    def where(self, knot: Knot) -> str:
        return f"body x = {float(knot.body[0]):.3f} m"


@dataclass(frozen=True)
class WayCourse:
    """A goal reached along a way: the route's polyline (n, 2) [m] (for a point goal
    without a route, the straight segment to it). Progress is the arc length covered
    less the distance from the way, less ``TURN_RADIUS`` times the heading error at a
    goal with a heading."""

    goal: Goal
    way: np.ndarray  # (n, 2) world points, the last one on the goal
    lookahead: float = 1.0
    headings: np.ndarray | None = None  # (n,) the route's heading from each point [rad]

    @cached_property
    def route(self) -> Route:
        return Route(self.way, headings=self.headings)

    @cached_property
    def pivots(self) -> tuple[tuple[float, float, float], ...]:
        """The route's turns in place by more than HEADING_TOL (:meth:`Route.pivots`)."""
        return self.route.pivots(HEADING_TOL)

    def _pivot_ahead(self, arc: float, yaw: float) -> tuple[float, float, float] | None:
        """The first pivot not yet behind ``arc`` [m] (nor within PIVOT_NEAR beyond it)
        whose turn the heading ``yaw`` [rad] has not made yet, or None."""
        for piv in self.pivots:
            if piv[0] + PIVOT_NEAR >= arc and abs(half_turn_error(piv[2], yaw)) > HEADING_TOL:
                return piv
        return None

    def heading_error(self, knot: Knot, ahead: float = 0.0) -> float:
        """The route's heading ``ahead`` [m] beyond the body's projection less the body's
        heading, modulo a half turn [rad] (0 within HEADING_TOL, or without headings)."""
        if self.headings is None:
            return 0.0
        xy = np.asarray(knot.body[:2], dtype=float)
        psi = self.route.heading_at(self.route.progress(xy) + ahead)
        err = half_turn_error(float(psi), heading_of(knot))
        return 0.0 if abs(err) <= HEADING_TOL else err

    @property
    def length(self) -> float:
        return self.route.length

    def _project(self, xy: np.ndarray) -> tuple[float, float]:
        """(arc length of xy's closest point on the way, its distance from it) [m]."""
        arc = self.route.progress(xy)
        return arc, float(np.linalg.norm(self.route.point_at(arc) - xy))

    def remaining(self, knot: Knot) -> float:
        """The way still to go from the body [m]."""
        arc, off = self._project(np.asarray(knot.body[:2], dtype=float))
        return self.length - arc + off

    def progress(self, knot: Knot) -> float:
        """Minus the way to go [m]: the route ahead, the distance from it, and TURN_RADIUS
        times the turns still to make (toward the route's heading PIVOT_NEAR ahead, and
        at each pivot beyond that), so that turning at a pivot is progress."""
        err = 0.0 if self.goal.heading is None else self.goal.heading_error(heading_of(knot))
        err += max(0.0, abs(self.heading_error(knot, PIVOT_NEAR)) - HEADING_TOL)
        arc, off = self._project(np.asarray(knot.body[:2], dtype=float))
        err += sum(abs(half_turn_error(after, before)) for at, before, after in self.pivots
                   if at > arc + PIVOT_NEAR)
        return -(self.length - arc + off) - TURN_RADIUS * err

    def reached(self, knot: Knot) -> bool:
        return self.goal.reached(knot.body[:2], heading_of(knot))

    def intent(self, knot: Knot) -> Intent:
        xy = np.asarray(knot.body[:2], dtype=float)
        end = self.way[-1]
        to_end = float(np.linalg.norm(end - xy))
        g, yaw = self.goal, heading_of(knot)
        turn = None
        if g.heading is not None and (to_end < TURN_NEAR or g.distance(xy) <= 0.0):
            turn = yaw + wrap_angle(g.heading - yaw)
        elif (err := self.heading_error(knot, TURN_AHEAD)) != 0.0:
            turn = yaw + err  # toward the route's heading ahead
        inside = not g.is_line and g.distance(xy) <= 0.0
        if inside or (to_end < 1e-6):
            box = None if g.is_line else _box(xy, xy, g.radius / 2)
            return Intent((0.0, 0.0), turn, box)
        arc = self.route.progress(xy)
        aim = self.route.point_at(arc + self.lookahead)
        box = None
        if (piv := self._pivot_ahead(arc, yaw)) is not None:
            # The route turns in place there (where the turned footprint fits): walk up
            # to it holding the heading, then turn on the spot.
            if arc >= piv[0] - PIVOT_NEAR:
                return Intent((0.0, 0.0), yaw + half_turn_error(piv[2], yaw),
                              _box(xy, xy, BOX_SLACK))
            held = half_turn_error(piv[1], yaw)
            turn = None if abs(held) <= HEADING_TOL else yaw + held
            aim = self.route.point_at(min(arc + self.lookahead, piv[0]))
            if piv[0] - arc < NEAR:  # no pace ends past it
                box = _box(xy, aim, PIVOT_NEAR / 2)
        step = aim - xy
        n = float(np.linalg.norm(step))
        if n < 1e-9:
            return Intent((0.0, 0.0), turn)
        direction = (float(step[0] / n), float(step[1] / n))
        if box is None and not g.is_line and to_end < NEAR:
            box = _box(xy, end, BOX_SLACK)
        return Intent(direction, turn, box)

    def reached_reason(self, knot: Knot, pace: int | None) -> str:
        when = "before the first pace" if pace is None else f"at the end of pace {pace}"
        if self.goal.is_line:
            return reached_reason(float(knot.body[0]), self.goal.x, pace)
        return (f"the body centre reached {self.where(knot)}, within the goal "
                f"{self.goal.describe()}, {when}")

    def exhausted_reason(self, max_paces: int, knot: Knot) -> str:
        if self.goal.is_line:
            return exhausted_reason(max_paces, float(knot.body[0]), self.goal.x)
        return (f"{max_paces} paces done without reaching the goal {self.goal.describe()}: "
                f"the body centre is at {self.where(knot)}, "
                f"{self.remaining(knot):.3f} m of the way to go")

    def where(self, knot: Knot) -> str:
        return (f"({float(knot.body[0]):.3f} m, {float(knot.body[1]):.3f} m), heading "
                f"{shown(math.degrees(wrap_angle(heading_of(knot))), '.1f')} deg")


def _box(a: np.ndarray, b: np.ndarray, slack: float) -> tuple[float, float, float, float]:
    return (float(min(a[0], b[0]) - slack), float(max(a[0], b[0]) + slack),
            float(min(a[1], b[1]) - slack), float(max(a[1], b[1]) + slack))
