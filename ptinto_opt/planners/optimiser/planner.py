"""The optimising planner: pace after pace from the start to the goal, certified.

Each pace is planned by :class:`~.pace.PacePlanner`; which pace is planned next, and from
where, is the search's (:mod:`.search`): greedy where every first plan works, back to an
earlier pace where none does. A run that cannot go on ends ``blocked`` with the search's
report, or at once ``impassable`` where :mod:`ptinto_opt.terrain.passability` proves that no
motion over the grid can cross a band ahead (nothing here raises for either).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import replace

import numpy as np

from ptinto_opt.errors import NoRoute
from ptinto_opt.navigation.goals import Goal
from ptinto_opt.planners.optimiser.course import LineCourse, WayCourse
from ptinto_opt.planners.optimiser.densify import Knot
from ptinto_opt.planners.optimiser.formulation import built_problems, pace_problems
from ptinto_opt.planners.optimiser.pace import PacePlanner
from ptinto_opt.planners.optimiser.params import PlannerParams
from ptinto_opt.planners.optimiser.search import Node, PaceSearch
from ptinto_opt.robot.footprint import smallest_width
from ptinto_opt.robot.trajectory import State, Trajectory
from ptinto_opt.runs.result import RunResult
from ptinto_opt.statics.start import start_pose
from ptinto_opt.terrain.enclosure import enclosure_of
from ptinto_opt.terrain.ground import Terrain, line_goal
from ptinto_opt.terrain.narrow import narrow_passage
from ptinto_opt.terrain.passability import impassable_ahead

DEFAULT_PARAMS = PlannerParams()
REROUTE_AHEAD = 1.0  # [m]
REROUTE_HALF = 0.75  # [m]


def prepare(params: PlannerParams = DEFAULT_PARAMS,
            on_compile: Callable[[], None] | None = None, navigation: bool = False) -> bool:
    """Build every pace problem the planner uses and wait for their compiled evaluations,
    the interior-point method's and Ipopt's (the first run on a machine compiles them,
    2-3 min; later runs load them from the cache). Calls ``on_compile`` first when
    something must be compiled. Returns whether the evaluations are compiled.
    ``navigation``: the heading and turning variants too (a run that turns, walks
    sideways or follows a route; a few minutes more the first time)."""
    if params.routing.routes:  # scipy's modules the routes use, loaded before planning
        import scipy.ndimage  # noqa: F401
        import scipy.sparse.csgraph  # noqa: F401

        from ptinto_opt.navigation import routes  # noqa: F401
    form, dense = params.problem_formulation, params.solver.dense_evals
    forms = [form]
    if navigation:  # a run that turns, walks sideways or follows a route
        forms += [replace(form, heading=True), replace(form, turning=True)]
    probs = [pp.problem for base in forms for f in (base, replace(base, samples=1))
             for pp in pace_problems(f, dense).values()]
    libs = [ev for p in probs for ev in (p.evals, p.ipopt_evals) if ev is not None]
    if on_compile is not None and any(ev.compiling for ev in libs):
        on_compile()
    return all([ev.wait() for ev in libs]) and bool(libs)


def make_course(terrain: Terrain, start_xy: tuple[float, float], goal: Goal,
                params: PlannerParams = DEFAULT_PARAMS, avoid: tuple = (),
                start_heading: float = 0.0, avoid_poses: tuple = ()
                ) -> tuple[LineCourse | WayCourse, str | None]:
    """How the run is steered, and why it has no route where it found none: along the
    route over the grid (:mod:`ptinto_opt.navigation.routes`, keeping out of ``avoid``
    and ``avoid_poses``); a line goal whose route is the straight way along +x (or
    without routes) straight ahead as ever; a point goal without a route along the
    straight segment to it. ``avoid``: stretches (x0, x1, y0, y1) [m] a run got blocked
    in at every heading tried; ``avoid_poses``: (x0, x1, y0, y1, heading) [m, rad], where
    it got blocked at that heading (:func:`learned_keepouts`)."""
    straight: LineCourse | WayCourse = (
        LineCourse(goal.x) if goal.is_line
        else WayCourse(goal, np.array([start_xy, (goal.x, goal.y)], dtype=float)))
    if not params.routing.routes:
        return straight, None
    from ptinto_opt.navigation.routes import plan_route  # deferred: scipy

    try:
        route = plan_route(terrain, start_xy, goal, avoid=avoid,
                           start_heading=start_heading, avoid_poses=avoid_poses)
    except NoRoute as exc:
        return straight, str(exc)
    way = np.asarray(route.points, dtype=float)
    if goal.is_line and len(way) == 2 and abs(way[1, 1] - way[0, 1]) <= 1e-9:
        return straight, None
    return WayCourse(goal, way, headings=route.headings), None


def learned_keepouts(stretch: tuple[float, float, float, float], heading: float,
                     avoid: tuple, avoid_poses: tuple) -> tuple[tuple, tuple]:
    """``(avoid, avoid_poses)`` after a run got blocked before ``stretch`` (x0, x1, y0,
    y1) [m] at ``heading`` [rad]: the pose (the stretch at that heading) is kept out of,
    so a re-route may pass there turned or go round; where the stretch meets one kept
    out at a heading already, the place failed again and both are kept out of at every
    heading (their bounding rectangle)."""
    def meets(a, b) -> bool:
        return a[0] <= b[1] and b[0] <= a[1] and a[2] <= b[3] and b[2] <= a[3]

    again = [k for k in avoid_poses if meets(k, stretch)]
    if not again:
        return avoid, (*avoid_poses, (*stretch, float(heading)))
    boxes = [stretch, *(k[:4] for k in again)]
    union = (min(b[0] for b in boxes), max(b[1] for b in boxes),
             min(b[2] for b in boxes), max(b[3] for b in boxes))
    return (*avoid, union), tuple(k for k in avoid_poses if k not in again)


def blocked_stretch(node: Node, course) -> tuple[float, float, float, float]:
    """The stretch (x0, x1, y0, y1) [m] a re-route keeps out of: 1.5 m square, 1 m ahead
    of where the search got furthest, along the course's direction there."""
    d = np.asarray(course.intent(node.end).direction, dtype=float)
    if not d.any():
        d = np.array([np.cos(node.end.yaw), np.sin(node.end.yaw)])
    c = node.end.body[:2] + REROUTE_AHEAD * d
    h = REROUTE_HALF
    return (float(c[0] - h), float(c[0] + h), float(c[1] - h), float(c[1] + h))


def planner_tilt(params: PlannerParams) -> float:
    """The most the body tilts in this planner's paces [rad]: roll and pitch each within
    ``limits.max_tilt``, so Lz within arccos(cos^2) of Z."""
    return float(np.arccos(np.cos(params.limits.max_tilt) ** 2))


def passage_note(terrain: Terrain, start_xy, goal: Goal, params: PlannerParams) -> str:
    """What the narrow-passage bound says of a way it does not prove closed: where it is
    narrower than the level robot, though not than the robot tilted as the planner may
    tilt it (docs/passability.md); else nothing."""
    level = narrow_passage(terrain, start_xy, goal, 0.0)
    tilt = planner_tilt(params)
    if level is None or level.width < smallest_width(tilt):  # proven, or not narrow
        return ""
    return (f"; the way passes a passage {level.width:.3f} m wide at its narrowest: "
            f"narrower than the level robot's smallest horizontal extent "
            f"({level.least:.3f} m), not than its smallest extent at tilts up to "
            f"{np.degrees(tilt):.1f} deg ({smallest_width(tilt):.3f} m), so not proven "
            "impassable")


def course_fields(course: LineCourse | WayCourse, start_xy: tuple[float, float]) -> dict:
    """What the summary reports of the course: its goal, and the way where there is one."""
    if isinstance(course, LineCourse):
        return {}
    g = course.goal
    out = {"goal": g.record(start_xy)}
    if len(course.way) > 2 or g.is_line:
        out["route"] = np.round(course.way, 6).tolist()
    return out


def plan(terrain: Terrain, start_xy: tuple[float, float] | None = None,
         goal_x: float | None = None, max_paces: int | None = None,
         params: PlannerParams = DEFAULT_PARAMS,
         progress: Callable[[int], None] | None = None,
         sink: Callable[[Trajectory], None] | None = None, *,
         goal: Goal | None = None, start_heading: float = 0.0,
         pace_planner: PacePlanner | None = None) -> RunResult:
    """Plan from the start to the goal; never raises for a blocked terrain.

    The goal is ``goal`` (PTINTO.md section 7: a line or a point, with a heading or not),
    else the line x >= ``goal_x`` (default: the terrain's goal, a point where it has a
    ``goal_y``); the robot starts in the rest
    pose turned to ``start_heading`` [rad].

    Returns a :class:`RunResult` with ``method: optimised`` whose trajectory is certified
    pace by pace by the invariant checker. With a ``sink``, rows are handed to it, in
    order, once no re-plan can revisit them (``Search.window_paces`` paces back), so
    memory stays flat in the walk's length; the result's trajectory is then its last row,
    and its wall time leaves out the sink's. Status ``impassable`` (the proof's rows and
    bound in ``extra``) comes with the rest pose alone.
    Raises StartError or GoalError for a start or goal it cannot walk from or to
    (:func:`~ptinto_opt.terrain.ground.line_goal`).

    Args:
        pace_planner: what plans each pace, built by the caller for ``terrain`` and
            ``params`` (a :class:`~.pace.PacePlanner` or a subclass); default
            ``PacePlanner(terrain, params)``.
    """
    t0 = time.perf_counter()
    start_xy = terrain.start_xy if start_xy is None else start_xy
    if goal is None and goal_x is None and terrain.goal_y is not None:
        goal = Goal(terrain.goal_x, terrain.goal_y)  # the terrain's default goal point
    if goal is None:
        goal = Goal(line_goal(terrain, start_xy, goal_x))
    max_paces = params.search.max_paces if max_paces is None else max_paces
    pose = start_pose(terrain, start_xy, heading=start_heading)  # sections 3 and 9
    feet, body = pose.feet, pose.body_pos
    first = State(1, "raise", body, pose.body_rot, pose.angles, feet, np.ones(6, dtype=bool))
    root = Node(0, Knot(body, 0.0, 0.0, feet, float(start_heading)),
                Trajectory.from_states([first]))
    course, no_route = make_course(terrain, start_xy, goal, params,
                                   start_heading=float(start_heading))
    goal_x = goal.x if goal.is_line else None
    final: list[Trajectory] = []  # the rows no re-plan can revisit, without a sink
    sink_time = 0.0  # what the sink took: export, not planning

    def on_final(node: Node) -> None:
        nonlocal sink_time
        if sink is None:
            final.append(node.rows)
            return
        t = time.perf_counter()
        sink(node.rows)
        sink_time += time.perf_counter() - t

    on_final(root)

    def impassable(reason: str, fields: dict) -> RunResult:  # proven before any pace
        return RunResult("optimised", terrain.name, "impassable", reason, 0, root.rows,
                         time.perf_counter() - t0 - sink_time, (), fields)

    closed = enclosure_of(terrain, feet, goal) if no_route is not None else None
    if closed is not None:  # no route and a proof that none exists
        return impassable(closed.reason,
                          {"impassable_rows": list(closed.rows),
                           "impassable_columns": list(closed.columns),
                           "impassable_needed_m": round(closed.needed, 6),
                           "impassable_bound_m": round(closed.bound, 6),
                           **course_fields(course, start_xy), "route_note": no_route})
    narrow = (narrow_passage(terrain, start_xy, goal, planner_tilt(params))
              if no_route is not None else None)
    if narrow is not None:  # no route and a passage narrower than the robot can be
        return impassable(narrow.reason,
                          {"impassable_rows": list(narrow.rows),
                           "impassable_columns": list(narrow.columns),
                           "impassable_width_m": round(narrow.width, 6),
                           "impassable_bound_m": round(narrow.least, 6),
                           "impassable_tilt_deg": round(float(np.degrees(narrow.tilt)), 3),
                           **course_fields(course, start_xy), "route_note": no_route})
    proof = (impassable_ahead(terrain, start_xy, goal_x, feet=feet)
             if isinstance(course, LineCourse) else None)
    if proof is not None:  # no search can cross it: say so at once
        return impassable(proof.reason,
                          {"impassable_rows": list(proof.rows),
                           "impassable_needed_m": round(proof.needed, 6),
                           "impassable_bound_m": round(proof.bound, 6)})
    planner = PacePlanner(terrain, params) if pace_planner is None else pace_planner
    build_time = time.perf_counter() - t0 - sink_time
    search = PaceSearch(planner, terrain, root, goal_x, max_paces, progress, on_final,
                        course)
    end = search.run()
    avoid: tuple = ()  # what the run learned from getting blocked: learned_keepouts
    avoid_poses: tuple = ()
    reroutes = 0
    counters = dict(end.counters)
    while (end.status == "blocked" and params.routing.routes
           and reroutes < params.routing.reroutes):
        # The paper's "go back and search for other alternatives": route again from
        # where the search got furthest, without the stretch ahead of it at the heading
        # that failed there (at every heading where it failed again).
        best = end.node
        reroutes += 1
        avoid, avoid_poses = learned_keepouts(blocked_stretch(best, course),
                                              float(best.end.yaw), avoid, avoid_poses)
        rerouted, why = make_course(terrain, tuple(best.end.body[:2]), goal, params,
                                    avoid, float(best.end.yaw), avoid_poses)
        if why is not None or not isinstance(rerouted, WayCourse):
            break
        for node in best.path()[1:]:
            on_final(node)
        course = rerouted
        restart = Node(best.depth, best.end, best.last_row(), swing=best.swing,
                       next_swing=best.next_swing)
        search = PaceSearch(planner, terrain, restart, goal_x, max_paces, progress,
                            on_final, course)
        end = search.run()
        counters = {k: counters.get(k, 0) + v for k, v in end.counters.items()}
    path = end.node.path()
    for node in path[1:]:
        on_final(node)
    times = tuple(n.time for n in path[1:])
    traj = Trajectory.concatenate(final) if sink is None else end.node.last_row()
    reason = end.reason
    if end.status != "reached" and no_route is not None:
        reason += f"; and no route leads around: {no_route}" + passage_note(
            terrain, start_xy, goal, params)
    return RunResult("optimised", terrain.name, end.status, reason, end.node.depth,
                     traj, time.perf_counter() - t0 - sink_time, times,
                     {"solves": planner.solves, "ipopt_solves": planner.ipopt_solves,
                      "warm_across": planner.warm_across,
                      "second_opinions": planner.second_opinions,
                      "second_opinion_successes": planner.second_successes,
                      "stalled_kept": planner.stalled_kept,
                      "solid_solves": planner.solid_solves,
                      "solid_successes": planner.solid_successes,
                      **course_fields(course, start_xy),
                      "route_note": no_route, "reroutes": reroutes,
                      **counters,
                      "build_time_s": round(build_time, 3),
                      "median_pace_time_s": float(np.median(times)) if times else 0.0,
                      # compiled evaluations replaced by interpreted ones (this process)
                      "solver_fallbacks": sum(
                          ev.fallbacks for pp in built_problems(params.solver.dense_evals)
                          for ev in (pp.problem.evals, pp.problem.ipopt_evals)
                          if ev is not None)})
