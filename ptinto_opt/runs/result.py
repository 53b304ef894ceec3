"""What a planner returns: the outcome of a planning run, either planner."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ptinto_opt.robot.trajectory import Trajectory
from ptinto_opt.runs.metrics import heading_deg, pace_advances, path_length_m


@dataclass(frozen=True)
class RunResult:
    """What a planner returns.

    Attributes:
        method: ``baseline``, ``baseline_lift25`` style names or ``optimised``.
        terrain: the terrain's name.
        status: ``reached``, ``impassable`` (proven: docs/passability.md), ``blocked``
            or ``paces_exhausted`` (movement lists also
            ``completed``); an export that fails the checker becomes ``check_failed``.
        reason: a sentence saying why the run ended (where and why when blocked).
        paces: paces begun.
        trajectory: every recorded state.
        wall_time_s: planning (compute) time [s].
        pace_times_s: compute time of each pace [s].
        extra: method-specific numbers for the summary (parameters, counters).
    """

    method: str
    terrain: str
    status: str
    reason: str
    paces: int
    trajectory: Trajectory
    wall_time_s: float
    pace_times_s: tuple[float, ...] = ()
    extra: dict = field(default_factory=dict)

    @property
    def distance_m(self) -> float:
        """PTINTO.md section 7: body centre x at the end minus at the start [m]; for a
        point goal, the horizontal displacement from start to end."""
        x = self.trajectory.body_pos[:, 0]
        return point_goal_distance(self, float(x[-1] - x[0]))

    @property
    def path_length_m(self) -> float:
        """Horizontal length of the body centre's path [m]."""
        return path_length_m(self.trajectory)

    @property
    def heading_deg(self) -> float:
        """The final heading [deg] (PTINTO.md section 7)."""
        return heading_deg(self.trajectory)

    def pace_advances(self) -> np.ndarray:
        """Body x advance of each pace [m]."""
        return pace_advances(self.trajectory)


def point_goal_distance(result: RunResult, distance_m: float) -> float:
    """PTINTO.md section 7's distance: the horizontal displacement from the start (the
    goal record's ``start_xy``) to the end for a point goal; else ``distance_m`` (the x
    advance)."""
    goal = result.extra.get("goal")
    if not goal or goal.get("y_m") is None:
        return distance_m
    end = result.trajectory.body_pos[-1]
    x0, y0 = goal["start_xy"]
    return float(np.hypot(end[0] - x0, end[1] - y0))
