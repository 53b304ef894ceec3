"""The optimising planner: pace after pace from the start to the goal, certified.

Each pace is planned by :class:`~.pace.PacePlanner` with the interior-point method; a pace
it cannot plan, or that barely advances, is planned again with Ipopt alone, and a pace
with no way on first sends the run one pace back, to re-plan the previous pace with
another landing. The stop rules are the shared ones of :mod:`ptinto_opt.paces`; a pace
that cannot be planned ends the run ``blocked`` with the reason (nothing here raises for
a blocked terrain).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from ..errors import NoSolutionFound
from ..geometry import PTINTO, STEP, rest_angles
from ..ground import Terrain, check_start, line_goal, rest_feet_world
from ..paces import PaceEnd, StopRules, run_paces
from ..run import RunResult
from ..trajectory import State, Trajectory
from .densify import Knot
from .formulation import pace_problems
from .pace import PacePlan, PacePlanner
from .params import PlannerParams

DEFAULT_PARAMS = PlannerParams()


def prepare(params: PlannerParams = DEFAULT_PARAMS,
            on_compile: Callable[[], None] | None = None) -> bool:
    """Build every pace problem the planner uses and wait for their compiled evaluations,
    the interior-point method's and Ipopt's (the first run on a machine compiles them,
    2-3 min; later runs load them from the cache). Calls ``on_compile`` first when
    something must be compiled. Returns whether the evaluations are compiled."""
    form, dense = params.formulation, params.solver.dense_evals
    probs = [pp.problem for f in (form, replace(form, samples=1))
             for pp in pace_problems(f, dense).values()]
    libs = [ev for p in probs for ev in (p.evals, p.ipopt_evals) if ev is not None]
    if on_compile is not None and any(ev.compiling for ev in libs):
        on_compile()
    return all([ev.wait() for ev in libs]) and bool(libs)


def plan_pace(planner: PacePlanner, pace: int, knot: Knot, start_row: Trajectory,
              exclude: frozenset = frozenset(), retry_on_failure: bool = True) -> PacePlan:
    """A pace planned with each of the planner's solvers in turn until one advances at
    least ``retry_advance`` (the interior-point method, then Ipopt alone: their optima
    differ slightly, and the fast path gives up on candidates sooner); the best plan is
    kept. Without ``retry_on_failure`` a first solver that fails ends it (NoSolutionFound).
    """
    best: PacePlan | None = None
    failure: NoSolutionFound | None = None
    for k, solver in enumerate(planner.solvers):
        if k and best is None and not retry_on_failure:
            break
        warm = planner.warm.snapshot()  # what the plans so far left, should they be kept
        try:
            plan = planner.plan_pace(pace, knot, start_row, solver, exclude)
        except NoSolutionFound as exc:
            failure = exc
            if best is not None:
                planner.warm.restore(warm)
            continue
        if best is None or plan.advance > best.advance:
            best = plan
        else:
            planner.warm.restore(warm)
        if best.advance >= planner.params.search.retry_advance:
            break
    if best is None:
        assert failure is not None
        raise failure
    return best


@dataclass
class _Done:
    """A planned pace: where it started, its index in the run's parts, its plan."""

    start: Knot
    part: int
    plan: PacePlan


def _way_on(planner: PacePlanner, pace: int, knot: Knot, parts: list[Trajectory],
            done: list[_Done]) -> tuple[PacePlan, bool]:
    """A pace after the fast solver found no way on from ``knot``, and whether the
    previous pace was re-planned for it.

    First one pace back: the previous pace without the landing it took may leave this one
    a way (the look-ahead only approximates the next pace); if both plan, the previous
    pace's rows are replaced in ``parts`` and ``done``. Otherwise Ipopt alone on this
    pace from where it starts. Raises NoSolutionFound when neither works.
    """
    if done:
        prev = done[-1]
        warm = planner.warm.snapshot()
        try:
            redo = plan_pace(planner, pace - 1, prev.start, _last(parts[:prev.part]),
                             frozenset({prev.plan.landing}), retry_on_failure=False)
            nxt = plan_pace(planner, pace, redo.end, _last([redo.traj]),
                            retry_on_failure=False)
        except NoSolutionFound:
            planner.warm.restore(warm)  # the failed tries' solutions are no hints
        else:
            parts[prev.part:] = [redo.traj]
            done[-1] = _Done(prev.start, prev.part, redo)
            return nxt, True
    return plan_pace(planner, pace, knot, _last(parts)), False


def _last(parts: list[Trajectory]) -> Trajectory:
    """The last row of the last non-empty part (where the next pace starts)."""
    traj = next(p for p in reversed(parts) if len(p))
    return traj.slice(len(traj) - 1)


def plan(terrain: Terrain, start_xy: tuple[float, float] | None = None,
         goal_x: float | None = None, max_paces: int | None = None,
         params: PlannerParams = DEFAULT_PARAMS,
         progress: Callable[[int], None] | None = None,
         sink: Callable[[Trajectory], None] | None = None) -> RunResult:
    """Plan from the start to the goal; never raises for a blocked terrain.

    Returns a :class:`RunResult` with ``method: optimised`` whose trajectory is certified
    pace by pace by the invariant checker. With a ``sink``, rows are handed to it, in
    order, once no re-plan can revisit them (``Search.window_paces`` paces back), so
    memory stays flat in the walk's length; the result's trajectory is then its last row,
    and its wall time leaves out the sink's.
    Raises StartError or GoalError for a start or goal it cannot walk from or to
    (:func:`~ptinto_opt.ground.line_goal`).
    """
    t0 = time.perf_counter()
    start_xy = terrain.start_xy if start_xy is None else start_xy
    goal_x = line_goal(terrain, start_xy, goal_x)
    max_paces = params.search.max_paces if max_paces is None else max_paces
    floor_z = check_start(terrain, start_xy)
    feet = rest_feet_world(start_xy, floor_z)
    body = np.array([start_xy[0], start_xy[1], floor_z + PTINTO.body_height])
    first = State(1, "raise", body, np.eye(3), rest_angles(), feet, np.ones(6, dtype=bool))
    parts = [Trajectory.from_states([first])]  # the rest pose, then one part per pace
    planner = PacePlanner(terrain, params)
    build_time = time.perf_counter() - t0
    done: list[_Done] = []
    at = Knot(body, 0.0, 0.0, feet)  # where the next pace starts
    flushed = 0  # parts before this index went to the sink (each keeps its last row)
    sink_times: list[float] = []  # what the sink took in each pace: export, not planning

    def one_pace(pace: int) -> PaceEnd:
        nonlocal at
        knot = at
        try:
            try:
                result, redone = plan_pace(planner, pace, knot, _last(parts),
                                           retry_on_failure=False), False
            except NoSolutionFound:
                result, redone = _way_on(planner, pace, knot, parts, done)
        except NoSolutionFound as exc:
            return PaceEnd(float(knot.body[0]),
                           blocked=f"pace {pace} at body x = {knot.body[0]:.3f} m: {exc}")
        revised = done[-1].plan.advance < STEP if redone else None
        if redone:
            knot = done[-1].plan.end
        done.append(_Done(knot, len(parts), result))
        parts.append(result.traj)
        at = result.end
        if sink is not None:
            sink_times.append(flush(len(parts) - params.search.window_paces))
        return PaceEnd(float(result.end.body[0]), result.advance < STEP,
                       revised_short=revised)

    def flush(upto: int) -> float:
        """Parts before ``upto`` to the sink; the time it took [s]."""
        nonlocal flushed
        t = time.perf_counter()
        for i in range(flushed, max(upto, 0)):
            if len(parts[i]):
                sink(parts[i])
                # A copy: a slice would keep the whole pace's arrays alive.
                parts[i] = Trajectory.concatenate([_last([parts[i]])])
        flushed = max(flushed, upto)
        del done[:-params.search.window_paces]
        return time.perf_counter() - t

    end = run_paces(one_pace, StopRules(goal_x, max_paces), progress=progress,
                    start_x=float(body[0]))
    sunk = sink_times + [0.0] * (len(end.pace_times) - len(sink_times))  # a blocked pace
    times = tuple(t - s for t, s in zip(end.pace_times, sunk, strict=True))
    if sink is None:
        traj = Trajectory.concatenate(parts)
    else:
        sink_times.append(flush(len(parts)))
        traj = _last(parts)
    return RunResult("optimised", terrain.name, end.status, end.reason, end.paces,
                     traj, time.perf_counter() - t0 - sum(sink_times), times,
                     {"solves": planner.solves, "ipopt_solves": planner.ipopt_solves,
                      "warm_across": planner.warm_across,
                      "second_opinions": planner.second_opinions,
                      "second_opinion_successes": planner.second_successes,
                      "build_time_s": round(build_time, 3),
                      "median_pace_time_s": float(np.median(times)) if times else 0.0,
                      # compiled evaluations replaced by interpreted ones (this process)
                      "solver_fallbacks": sum(
                          ev.fallbacks for probs in (planner.problems, planner.coarse)
                          for pp in probs.values()
                          for ev in (pp.problem.evals, pp.problem.ipopt_evals)
                          if ev is not None)})
