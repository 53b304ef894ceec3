"""Running a movement list: one trajectory from the rest pose, either planner per command.

What each command does and how a run ends is documented in ``docs/movement-lists.md``.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import replace

import numpy as np

from ..baseline import DEFAULT_MAX_PACES, Walker, lower_blocked_reason, one_pace, rotate
from ..errors import MovementListError, NoSolutionFound
from ..frames import rpy_from_rot
from ..geometry import PTINTO, STEP, TRIPODS
from ..ground import Terrain, check_start
from ..paces import PaceEnd, StopRules, run_paces
from ..run import RunResult
from ..trajectory import State, Trajectory
from .parse import (
    Angles,
    Baseline,
    Command,
    Height,
    Lower,
    PlanTo,
    Progress,
    Raise,
    Rotate,
    Walk,
    check_sequence,
)

MAX_YAW = math.radians(0.5)  # [rad] the most yaw an optimiser start may drop (half a Deg)


def run_movement_list(commands: Sequence[Command], terrain: Terrain,
                      start_xy: tuple[float, float] | None = None, *, params=None,
                      progress: Callable[[int], None] | None = None,
                      start_heading: float = 0.0) -> RunResult:
    """Run the commands as one trajectory from the rest pose at ``start_xy``.

    Pace numbers continue across commands and the swing tripod alternates with them
    ({1,3,5} in pace 1); ``walk``, ``plan-to`` and ``raise`` begin paces, the other
    sections belong to the pace begun last. An optimiser pace starts from the current
    state (:func:`knot_from_state`); baseline paces and sections run on a stepwise
    ``Walker`` restarted from it.

    Args:
        commands: from :func:`parse_movement_list` (checked again with
            :func:`check_sequence`).
        terrain: the ground.
        start_xy: the body centre's start [m]; default ``terrain.start_xy``.
        params: the optimiser's ``PlannerParams`` (default ones).
        progress: called with the pace number after each pace or section.
        start_heading: the rest pose's heading [rad] (PTINTO.md section 7).

    Returns:
        A RunResult with ``method: movements`` and status ``reached`` (every ``plan-to``
        reached), ``completed`` (no ``plan-to``), ``paces_exhausted`` (a ``plan-to``
        after ``params.search.max_paces`` paces) or ``blocked``: a blocked section or pace ends
        the run, it never raises for one.

    Raises:
        MovementListError: a command that cannot run where it stands.
        StartError: the rest footprints at the start are not on one height.
    """
    check_sequence(commands)
    if not commands:
        raise MovementListError("<movements>: no commands")
    return _Runner(terrain, start_xy, params, progress, start_heading).run(commands)


def knot_from_state(state: State):
    """The optimiser's start ``Knot`` of a six-supported state, and the yaw it drops.

    B = Rz(yaw) Ry(pitch) Rx(roll) (pinocchio's RPY); a knot has roll and pitch only.
    The stepwise method's full ``angles`` section leaves yaw = 0 (its X has no y
    component), but a partial one (stopped by an inadmissible turn) leaves a little
    (< 0.1 deg on the random terrains); the pace then turns it back in its first state,
    and :meth:`PacePlanner.plan_pace` certifies that state together with ``state``. More than
    :data:`MAX_YAW` blocks the pace.
    """
    from ..optimiser import Knot

    roll, pitch, yaw = (float(v) for v in rpy_from_rot(np.asarray(state.body_rot)))
    knot = Knot(np.array(state.body_pos, dtype=float), roll, pitch,
                np.array(state.feet_world, dtype=float))
    return knot, yaw


class _Runner:
    """One run of a movement list: the rows so far, the walker, the planner, counters."""

    def __init__(self, terrain, start_xy, params, progress, heading: float = 0.0) -> None:
        from ..optimiser import PlannerParams  # deferred: casadi

        self.t0 = time.perf_counter()
        self.terrain = terrain
        self.params = PlannerParams() if params is None else params
        self.progress = progress
        start_xy = terrain.start_xy if start_xy is None else start_xy
        floor_z = check_start(terrain, start_xy, PTINTO, heading)
        self.walker = Walker(terrain, PTINTO, start_xy, floor_z, heading)
        self.parts = [self.walker.trajectory()]  # the rest row: pace 1, raise, step 0
        self.last_pace = 0  # paces begun
        self.planner = None  # built at the first optimiser pace
        self.pace_time: dict[int, float] = {}
        self.impasse: list[tuple[int, int]] = []  # consecutive baseline paces stuck at once
        self.short = 0  # consecutive optimiser paces that advanced less than one Step
        self.counts = {"optimiser_paces": 0, "baseline_paces": 0, "rotating_paces": 0,
                       "sections": 0}

    # -- bookkeeping ---------------------------------------------------------------------
    def last_row(self) -> Trajectory:
        """The last recorded row, as a one-row Trajectory (where the next pace starts)."""
        part = self.parts[-1]
        return part.slice(len(part) - 1)

    def state(self) -> State:
        return self.last_row().state(0)

    def _append(self, traj, pace: int, t_start: float) -> None:
        if len(traj):
            self.parts.append(traj)
        self.pace_time[pace] = self.pace_time.get(pace, 0.0) + time.perf_counter() - t_start
        if self.progress is not None:
            self.progress(pace)

    def _walker(self, pace: int) -> Walker:
        """The walker restarted from the current state, recording rows of ``pace``."""
        s = self.state()
        w = self.walker
        w.pace = pace
        w.restart_from(s.body_pos, s.body_rot, s.feet_world, s.supp, section=s.section)
        return w

    def _walker_rows(self) -> Trajectory:
        return self.walker.trajectory().slice(1)  # after the restart row

    # -- the run -------------------------------------------------------------------------
    def run(self, commands: Sequence[Command]) -> RunResult:
        status = reason = None
        done = 0
        for cmd in commands:
            if not isinstance(cmd, Baseline):
                self.impasse.clear()
            if not isinstance(cmd, Walk | PlanTo):
                self.short = 0
            stop = self.execute(cmd)
            if stop is not None:
                status, reason = stop
                break
            done += 1
        x = float(self.state().body_pos[0])
        if status is None:
            targets = [c for c in commands if isinstance(c, PlanTo)]
            if targets:
                status = "reached"
                reason = (f"all {done} commands ran; the last plan-to target x >= "
                          f"{targets[-1].x_m:g} m ({targets[-1].where}) was reached; the "
                          f"body centre ended at x = {x:.3f} m")
            else:
                status = "completed"
                reason = (f"all {done} commands ran; the body centre ended at x = {x:.3f} m")
            up = np.flatnonzero(~np.asarray(self.state().supp, dtype=bool)) + 1
            if up.size:  # a list may end between a raise and its lower
                reason += (f"; legs {', '.join(str(j) for j in up)} are still raised (the "
                           "list ends before their lower)")
        traj = Trajectory.concatenate(self.parts)
        source = commands[0].source
        extra = {"movement_list": source, "commands": len(commands), "commands_run": done,
                 **self.counts,
                 "solves": 0 if self.planner is None else self.planner.solves}
        times = tuple(round(self.pace_time.get(p, 0.0), 6)
                      for p in range(1, self.last_pace + 1))
        return RunResult("movements", self.terrain.name, status, reason, self.last_pace,
                         traj, time.perf_counter() - self.t0, times, extra)

    def execute(self, cmd: Command) -> tuple[str, str] | None:
        """Run one command; returns (status, reason) when it ends the run."""
        if isinstance(cmd, Walk):
            return self._paces(cmd, self._optimiser_pace, StopRules(None, cmd.paces))
        if isinstance(cmd, PlanTo):
            return self._paces(cmd, self._optimiser_pace,
                               StopRules(cmd.x_m, self.params.search.max_paces))
        if isinstance(cmd, Baseline):
            # The paper's impasse rule is the baseline pace's own.
            return self._paces(cmd, self._baseline_pace,
                               StopRules(None, cmd.paces, short_limit=None))
        if isinstance(cmd, Rotate):
            return self._rotate(cmd)
        return self._section(cmd)

    def _paces(self, cmd: Command, pace: Callable[[Command, int], PaceEnd],
               rules: StopRules) -> tuple[str, str] | None:
        """Paces of one command on the shared pace loop; a ``plan-to`` that runs out of
        paces, or a blocked pace, ends the run."""
        end = run_paces(lambda n: pace(cmd, n), replace(rules, where=f" ({cmd.where})"),
                        first=self.last_pace + 1, short=self.short,
                        start_x=float(self.state().body_pos[0]))
        self.short = end.short
        if end.status == "blocked" or (end.status == "paces_exhausted"
                                       and rules.goal_x is not None):
            return end.status, end.reason
        return None

    # -- the optimiser -------------------------------------------------------------------
    def _optimiser_pace(self, cmd: Command, pace: int) -> PaceEnd:
        from ..optimiser import PacePlanner  # deferred: casadi

        t = time.perf_counter()
        self.last_pace = pace
        state = self.state()
        knot, yaw = knot_from_state(state)
        x = float(state.body_pos[0])
        if abs(yaw) > MAX_YAW:
            self.pace_time[pace] = time.perf_counter() - t
            return PaceEnd(x, blocked=(
                f"pace {pace} at body x = {x:.3f} m ({cmd.where}): the body is turned by "
                f"{math.degrees(yaw):.4f} deg about the vertical, more than the "
                f"{math.degrees(MAX_YAW):g} deg an optimiser pace may turn it back in its "
                "first step (its start has roll and pitch only)"))
        if self.planner is None:
            self.planner = PacePlanner(self.terrain, self.params)
        try:
            plan = self.planner.plan_pace(pace, knot, self.last_row(),
                                          self.planner.first_solver)
        except NoSolutionFound as exc:
            self.pace_time[pace] = time.perf_counter() - t
            return PaceEnd(x, blocked=f"pace {pace} at body x = {x:.3f} m ({cmd.where}): "
                                      f"{exc}")
        self.counts["optimiser_paces"] += 1
        self._append(plan.traj, pace, t)
        return PaceEnd(float(plan.end.body[0]), plan.advance < STEP)

    # -- the paper's method --------------------------------------------------------------
    def _baseline_pace(self, cmd: Baseline, pace: int) -> PaceEnd:
        t = time.perf_counter()
        self.last_pace = pace
        w = self._walker(pace)
        lift = None if cmd.lift_cm is None else cmd.lift_cm / 100.0
        stop = one_pace(w, TRIPODS[(pace - 1) % 2], lift, self.impasse)
        self.counts["baseline_paces"] += 1
        self._append(self._walker_rows(), pace, t)
        return PaceEnd(float(w.pos[0]), blocked=None if stop is None
                       else f"{stop} ({cmd.where})")

    def _rotate(self, cmd: Rotate) -> tuple[str, str] | None:
        """Rotating paces of the paper's method until the turn is made or blocked."""
        began = [0.0]

        def walker_at(pace: int) -> Walker:
            began[0] = time.perf_counter()
            self.last_pace = pace
            return self._walker(pace)

        def after(pace: int) -> None:
            self.counts["rotating_paces"] += 1
            self._append(self._walker_rows(), pace, began[0])

        lift = None if cmd.lift_cm is None else cmd.lift_cm / 100.0
        end = rotate(walker_at, math.radians(cmd.angle_deg), lift, self.last_pace + 1,
                     DEFAULT_MAX_PACES, after)
        return None if end.status == "completed" else (end.status,
                                                       f"{end.reason} ({cmd.where})")

    def _section(self, cmd: Command) -> tuple[str, str] | None:
        t = time.perf_counter()
        if isinstance(cmd, Raise):
            self.last_pace += 1
        pace = max(self.last_pace, 1)
        swing = TRIPODS[(pace - 1) % 2]
        w = self._walker(pace)
        stop = None
        if isinstance(cmd, Raise):
            w.raise_feet(swing, None if cmd.lift_cm is None else cmd.lift_cm / 100.0)
        elif isinstance(cmd, Progress):
            w.progress(swing)
        elif isinstance(cmd, Lower):
            _, leg = w.lower()
            if leg is not None:
                stop = ("blocked", lower_blocked_reason(w, leg, cmd.where))
        elif isinstance(cmd, Angles):
            # The plane of the tripod that swung last: the next stance tripod.
            w.adapt_angles(TRIPODS[(self.last_pace + 1) % 2])
        elif isinstance(cmd, Height):
            w.relocate_height()
        self.counts["sections"] += 1
        self._append(self._walker_rows(), pace, t)
        return stop
