"""The paper's method run pace by pace (PTINTO.md section 4) on the shared pace loop."""

from __future__ import annotations

import math
import time
from collections.abc import Callable

import numpy as np

from ptinto_opt.input_limits import shown
from ptinto_opt.planners.baseline.stepwise import Walker
from ptinto_opt.planners.paces import PaceEnd, StopRules, run_paces
from ptinto_opt.robot.geometry import PTINTO, TRIPODS, RobotGeometry
from ptinto_opt.runs.result import RunResult
from ptinto_opt.statics.start import start_pose
from ptinto_opt.terrain.ground import Terrain, line_goal

# The literal method stretches the stance legs to the end of their range in the raise and
# then creeps forward by a few cm per pace, so a goal 5 m ahead takes over a hundred paces;
# with the lift deviation a pace is tens of cm. 400 paces let the literal baseline creep
# 5 m at 1.25 cm per pace, while still bounding a run that makes no headway.
DEFAULT_MAX_PACES = 400


def walk_stepwise(terrain: Terrain, start_xy: tuple[float, float] | None = None,
                  goal_x: float | None = None, max_paces: int | None = None,
                  lift: float | None = None, geo: RobotGeometry = PTINTO,
                  progress: Callable[[int], None] | None = None,
                  start_heading: float = 0.0) -> RunResult:
    """Walk with the paper's stepwise method until the goal, a block, or ``max_paces``.

    Args:
        terrain: the ground.
        start_xy: the body centre's start above the ground [m]; default ``terrain.start_xy``.
        goal_x: the goal: the body centre's x at least this [m]; default ``terrain.goal_x``.
        max_paces: paces to try at most; default :data:`DEFAULT_MAX_PACES`.
        lift: None for the paper's literal method; otherwise the documented deviation: the
            raise ends as soon as every swing foot is at least ``lift`` [m] above its
            height at the start of the section.
        geo: the robot.
        progress: called with the pace number at the end of each pace.
        start_heading: the rest pose's heading [rad] (PTINTO.md section 7); the method
            walks straight along it (its progress is along Lx), toward the line goal; a
            heading away from the goal (cos < 0) ends ``blocked`` at once, with no pace.

    Returns:
        The run; a blocked run returns the trajectory up to the stop (never raises).

    Raises:
        StartError: the six rest footprints at the start are not on one height.
        GoalError: a goal at or behind the start (:func:`~ptinto_opt.terrain.ground.line_goal`).
    """
    t_start = time.perf_counter()
    start_xy = terrain.start_xy if start_xy is None else start_xy
    goal_x = line_goal(terrain, start_xy, goal_x)
    pose = start_pose(terrain, start_xy, geo, start_heading)
    if math.cos(start_heading) < -1e-9:  # every pace along it goes away from the line
        return rest_run(terrain, start_xy, lift, geo, start_heading, (
            f"the paper's method walks straight along its heading "
            f"({shown(math.degrees(start_heading))} deg), away from the line goal "
            f"x >= {goal_x:.3f} m: no pace was made"))
    walker = Walker(terrain, geo, start_xy, pose.floor_z, start_heading, pose)
    impasse: list[tuple[int, int]] = []  # consecutive paces whose progress hit a block

    def pace(n: int) -> PaceEnd:
        walker.pace = n
        stop = one_pace(walker, TRIPODS[(n - 1) % 2], lift, impasse)  # pace 1: {1,3,5}
        return PaceEnd(float(walker.pos[0]), blocked=stop)

    # The paper's impasse rule is part of its pace (it ends the pace before the lower).
    max_paces = DEFAULT_MAX_PACES if max_paces is None else max_paces
    end = run_paces(pace, StopRules(goal_x, max_paces, short_limit=None), progress=progress,
                    start_x=float(walker.pos[0]))
    method = method_name(lift)
    return RunResult(
        method=method,
        terrain=terrain.name,
        status=end.status,
        reason=end.reason,
        paces=end.paces,
        trajectory=walker.trajectory(),
        wall_time_s=time.perf_counter() - t_start,
        pace_times_s=end.pace_times,
        extra={"lift_cm": None if lift is None else round(lift * 100, 6)},
    )


def one_pace(walker: Walker, swing: tuple[int, ...], lift: float | None,
             impasse: list[tuple[int, int]]) -> str | None:
    """The five sections of pace ``walker.pace``; returns the blocked reason or None.

    ``impasse`` carries (pace, leg) of the consecutive paces whose progress hit a block
    before a single Step; two in a row end the run.
    """
    pace = walker.pace
    walker.raise_feet(swing, lift)
    steps, leg, cause = walker.progress(swing)
    if cause == "block" and steps == 0:
        impasse.append((pace, int(leg)))
    else:
        impasse.clear()
    if len(impasse) >= 2:
        (p0, l0), (p1, l1) = impasse[-2], impasse[-1]
        return (f"impasse at pace {p1}, section progress, leg {l1 + 1}, body x = "
                f"{walker.pos[0]:.3f} m: the raised foot of leg {l1 + 1} hit the front of "
                f"a block before the body advanced one Step (1 cm), as did leg {l0 + 1} in "
                f"pace {p0}: two consecutive paces without progress")
    _, blocked = walker.lower()
    if blocked is not None:
        return lower_blocked_reason(walker, blocked)
    walker.adapt_angles(swing)  # the tripod that just swung leans in the next pace
    walker.relocate_height()
    return None


def lower_blocked_reason(walker: Walker, leg: int, where: str | None = None) -> str:
    """Why the lower of pace ``walker.pace`` stopped: lifted ``leg`` (0-based) out of range.

    ``where`` (e.g. a movement list's line) is put in brackets after the section's name.
    """
    section = "section lower" if where is None else f"section lower ({where})"
    a = np.degrees(walker.angles[leg])
    above = walker.feet[leg, 2] - float(walker.floor(walker.feet[leg]))
    return (f"blocked at pace {walker.pace}, {section}, leg {leg + 1}, body x = "
            f"{walker.pos[0]:.3f} m: the lifted leg exhausted its range (angles "
            f"{a[0]:.1f}, {a[1]:.1f}, {a[2]:.1f} deg) without reaching the ground, "
            f"its foot still {above:.3f} m above the floor")


def method_name(lift: float | None) -> str:
    """``baseline`` for the literal method, ``baseline_liftNN`` with a lift of NN cm."""
    return "baseline" if lift is None else f"baseline_lift{round(lift * 100)}"


def rest_run(terrain: Terrain, start_xy: tuple[float, float], lift: float | None = None,
             geo: RobotGeometry = PTINTO, start_heading: float = 0.0,
             reason: str = "") -> RunResult:
    """A baseline run that does not walk: the rest pose alone, ``blocked`` for ``reason``
    (a goal the paper's straight walk cannot head for)."""
    t0 = time.perf_counter()
    pose = start_pose(terrain, start_xy, geo, start_heading)
    walker = Walker(terrain, geo, start_xy, pose.floor_z, start_heading, pose)
    method = method_name(lift)
    return RunResult(method, terrain.name, "blocked", reason, 0, walker.trajectory(),
                     time.perf_counter() - t0, (),
                     {"lift_cm": None if lift is None else round(lift * 100, 6)})
