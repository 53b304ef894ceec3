"""The optimiser's steered commands of a movement list: ``turn A`` and ``walk-to X Y [H]``.

Each is a loop of optimiser paces with an :class:`~ptinto_opt.planners.optimiser.setting.Intent`
per pace and its own stop rules (``docs/movement-lists.md``); the runner plans and records
each pace through a :data:`PlanStep`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ptinto_opt.input_limits import shown
from ptinto_opt.navigation.goals import Goal, wrap_angle
from ptinto_opt.robot.geometry import DEG_STEP

TURN_DONE = math.radians(0.5)  # [rad] a turn with less than this left is completed
TURN_BOX = 0.1  # [m] a turn in place keeps the body centre within this of its start, per axis


@dataclass(frozen=True)
class Stepped:
    """A recorded optimiser pace: its start and end knots and its advance [m] along the
    intent (:meth:`Intent.advance`)."""

    start: object  # Knot
    end: object  # Knot
    advance: float


# plan_step(pace, intent_of) plans, certifies and records one pace whose intent is
# intent_of(start knot); the Stepped pace, or why it could not be planned.
PlanStep = Callable[[int, Callable], "Stepped | str"]


@dataclass(frozen=True)
class FinalPace:
    """A pace the search made final, taken when the search handed it over (the search
    keeps only the last row of a final node afterwards): its number, its rows, its end
    knot and what planning it took [s]."""

    depth: int
    rows: object  # Trajectory
    end: object  # Knot
    time: float


@dataclass(frozen=True)
class SteerEnd:
    """How a steered command ended: ``status`` None (done: the run goes on), blocked or
    paces_exhausted, with the ``reason``."""

    status: str | None
    reason: str


def turn_in_place(plan_step: PlanStep, first: int, start, angle: float, max_paces: int,
                  where: str) -> SteerEnd:
    """Optimiser paces turning in place from ``start`` (the knot before the command) by
    ``angle`` [rad]: done when less than 0.5 deg is left; blocked by a pace that cannot be
    planned or by two consecutive paces that each turned less than one Deg while 1 deg or
    more is left; paces_exhausted after ``max_paces`` paces."""
    from ptinto_opt.planners.optimiser.setting import Intent  # deferred: the optimiser package

    target = float(start.yaw) + angle
    x, y = (float(v) for v in start.body[:2])
    box = (x - TURN_BOX, x + TURN_BOX, y - TURN_BOX, y + TURN_BOX)
    intent = Intent((0.0, 0.0), target, box)
    deg = math.degrees
    left = target - float(start.yaw)
    short = 0
    for n in range(first, first + max_paces):
        if abs(left) < TURN_DONE:
            break
        out = plan_step(n, lambda knot: intent)
        if isinstance(out, str):
            return SteerEnd("blocked", f"turn blocked: {out}")
        left = target - float(out.end.yaw)
        turned = abs(float(out.end.yaw) - float(out.start.yaw))
        short = short + 1 if turned < DEG_STEP else 0
        if abs(left) < TURN_DONE:
            break
        if short >= 2 and abs(left) >= DEG_STEP:
            return SteerEnd("blocked", f"turn blocked at pace {n} ({where}): 2 paces in a "
                            f"row turned less than one Deg (1 deg), "
                            f"{shown(deg(left), '.2f')} deg left of {shown(deg(angle))} deg")
    else:
        return SteerEnd("paces_exhausted", f"{max_paces} turning paces done with "
                        f"{shown(deg(left), '.2f')} deg left of {shown(deg(angle))} deg "
                        f"({where})")
    return SteerEnd(None, f"turned {shown(deg(angle - left), '.2f')} deg of "
                          f"{shown(deg(angle))} deg")


def walk_to(planner, start, start_row, done: int, goal: Goal, max_paces: int,
            where: str, on_pace: Callable[[int], None] | None,
            on_final: Callable[[FinalPace], None]) -> SteerEnd:
    """Optimiser paces ``done`` + 1, ... from ``start`` (the knot of ``start_row``, the
    state before the command) toward the goal point along the straight way to it
    (:class:`~ptinto_opt.planners.optimiser.course.WayCourse`), planned by the optimiser's search
    (:class:`~ptinto_opt.planners.optimiser.search.PaceSearch`: its alternatives, re-plans and
    stop rules): done when the goal is reached (at once if it is already); blocked or
    paces_exhausted after ``max_paces`` paces as the search says; ``on_pace``: called with
    each pace's number as the search plans it; ``on_final``: with each pace made
    (:class:`FinalPace`), in order, as soon as no re-plan can change it (at most the
    search's window behind the pace planned), so that memory does not grow with the
    walk. Returns the end."""
    from ptinto_opt.planners.optimiser.course import WayCourse  # deferred: the optimiser package
    from ptinto_opt.planners.optimiser.search import Node, PaceSearch

    course = WayCourse(goal, np.array([start.body[:2], goal.point], dtype=float))
    root = Node(done, start, start_row, score=course.progress(start))

    def final(node) -> None:  # its rows now: the search cuts them once it moves on
        on_final(FinalPace(node.depth, node.rows, node.end, node.time))

    search = PaceSearch(planner, planner.terrain, root, None, done + max_paces,
                        on_pace, final, course)
    end = search.run()
    for node in end.node.path()[1:]:
        final(node)
    if end.status == "reached":
        return SteerEnd(None, end.reason)
    reason = end.reason
    if end.status == "paces_exhausted":
        reason = course.exhausted_reason(max_paces, end.node.end)
    return SteerEnd(end.status, f"walk-to {end.status.replace('_', ' ')}: {reason} "
                    f"({where})")


def goal_of(x: float, y: float, heading_deg: float | None) -> Goal:
    """The point goal of ``walk-to`` (radius 25 cm, section 7)."""
    return Goal(x, y, heading=None if heading_deg is None
                else wrap_angle(math.radians(heading_deg)))
