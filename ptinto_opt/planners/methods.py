"""The three methods every comparison runs, named once.

``optimised`` (the optimising planner), ``baseline`` (the paper's stepwise method as
published) and ``baseline_lift25`` (the stepwise method with the raise ended at 25 cm,
PTINTO.md section 4). The CLI's ``compare`` and the benchmark scripts run them from here.
"""

from __future__ import annotations

import math

from ptinto_opt.input_limits import shown
from ptinto_opt.planners.baseline import walk_stepwise
from ptinto_opt.robot import frames
from ptinto_opt.runs.result import RunResult
from ptinto_opt.terrain.ground import Terrain

_LIFT = {"baseline": None, "baseline_lift25": 0.25}  # [m]
BASELINES = tuple(_LIFT)  # the paper's method, literal and with lift 25 cm
COMPARED = ("optimised", *BASELINES)


def run_method(method: str, terrain: Terrain, **kwargs) -> RunResult:
    """Plan ``terrain`` with one of :data:`COMPARED`; ``kwargs`` go to the planner
    (``start_xy``, ``goal_x``, ``max_paces``)."""
    if method == "optimised":
        from ptinto_opt.planners.optimiser import plan  # deferred: casadi

        return plan(terrain, **kwargs)
    return walk_stepwise(terrain, lift=_LIFT[method], **kwargs)


def baseline_toward(method: str, terrain: Terrain, start_xy: tuple[float, float], goal,
                    start_heading: float = 0.0, max_paces: int | None = None) -> RunResult:
    """A baseline run reported against ``goal``
    (a :class:`~ptinto_opt.navigation.goals.Goal`) as the
    optimiser's is. The paper's method walks straight along its heading: for a point goal
    it walks toward the line x >= the goal's x (when that lies ahead of the start), and
    its run is ``reached`` only if it ends within the point goal (its heading included);
    otherwise it keeps its status where that was not ``reached`` and is ``blocked`` where
    it was, the reason saying where it ended."""
    from dataclasses import replace

    from ptinto_opt.planners.baseline.walk import rest_run

    if goal.is_line:
        return walk_stepwise(terrain, lift=_LIFT[method], start_xy=start_xy, goal_x=goal.x,
                             max_paces=max_paces, start_heading=start_heading)
    if goal.x > start_xy[0] + 1e-6:
        run = walk_stepwise(terrain, lift=_LIFT[method], start_xy=start_xy, goal_x=goal.x,
                            max_paces=max_paces, start_heading=start_heading)
    else:
        run = rest_run(terrain, start_xy, lift=_LIFT[method], start_heading=start_heading,
                       reason="the paper's method walks straight ahead only: the goal "
                              "point is not ahead of the start")
    end = run.trajectory.body_pos[-1]
    heading = float(frames.heading(run.trajectory.body_rot[-1]))
    extra = dict(run.extra, goal=goal.record(start_xy))
    if goal.reached(end[:2], heading):
        return replace(run, status="reached", extra=extra,
                       reason=f"the body centre ended at ({end[0]:.3f} m, {end[1]:.3f} m), "
                              f"within the goal {goal.describe()}")
    status = "blocked" if run.status in ("reached", "blocked") else run.status
    missed = f"{goal.distance(end[:2]):.3f} m from the goal {goal.describe()}"
    if goal.distance(end[:2]) <= 0.0:  # inside the radius: the heading was missed
        missed = (f"inside the goal's radius, at heading {shown(math.degrees(heading), '.1f')} deg "
                  f"against the goal's {shown(math.degrees(goal.heading))} deg")
    ended = f"it ended at ({end[0]:.3f} m, {end[1]:.3f} m), {missed}"
    if run.paces == 0:  # rest_run: its reason already says why it did not walk
        return replace(run, status=status, extra=extra, reason=f"{run.reason}; {ended}")
    return replace(run, status=status, extra=extra, reason=(
        f"{run.reason}; the paper's method walks straight only: {ended}"))

