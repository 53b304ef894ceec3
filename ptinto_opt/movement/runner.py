"""Running a movement list: one trajectory from the rest pose, either planner per command.

What each command does and how a run ends is documented in ``docs/movement-lists.md``.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import replace

import numpy as np

from ptinto_opt.errors import MovementListError, NoSolutionFound
from ptinto_opt.movement.parse import (
    Angles,
    Baseline,
    Command,
    Height,
    Lower,
    PlanTo,
    Progress,
    Raise,
    Rotate,
    Turn,
    Walk,
    WalkTo,
    check_sequence,
)
from ptinto_opt.movement.steer import FinalPace, SteerEnd, Stepped, goal_of, turn_in_place, walk_to
from ptinto_opt.navigation.goals import wrap_angle
from ptinto_opt.planners.baseline import (
    DEFAULT_MAX_PACES,
    Walker,
    lower_blocked_reason,
    one_pace,
    rotate,
)
from ptinto_opt.planners.paces import PaceEnd, StopRules, run_paces
from ptinto_opt.robot.frames import rpy_from_rot
from ptinto_opt.robot.geometry import PTINTO, STEP, TRIPODS
from ptinto_opt.robot.trajectory import State, Trajectory
from ptinto_opt.runs.result import RunResult
from ptinto_opt.statics.start import start_pose
from ptinto_opt.terrain.ground import Terrain

# [rad] the most yaw a straight optimiser pace (a walk along +x) drops: the plain pace
# turns it back in its first state, as it does after a partial stepwise angles section.
MAX_YAW = math.radians(0.5)


def run_movement_list(commands: Sequence[Command], terrain: Terrain,
                      start_xy: tuple[float, float] | None = None, *, params=None,
                      progress: Callable[[int], None] | None = None,
                      start_heading: float = 0.0,
                      sink: Callable[[Trajectory], None] | None = None) -> RunResult:
    """Run the commands as one trajectory from the rest pose at ``start_xy``.

    Pace numbers continue across commands and the swing tripod alternates with them
    ({1,3,5} in pace 1); ``walk``, ``plan-to``, ``walk-to``, ``turn``, ``baseline``,
    ``rotate`` and ``raise`` begin paces, the other sections belong to the pace begun
    last. An optimiser pace starts from the current state (:func:`knot_from_state`);
    baseline paces and sections run on a stepwise ``Walker`` restarted from it.

    Args:
        commands: from :func:`parse_movement_list` (checked again with
            :func:`check_sequence`).
        terrain: the ground.
        start_xy: the body centre's start [m]; default ``terrain.start_xy``.
        params: the optimiser's ``PlannerParams`` (default ones).
        progress: called with the pace number after each pace or section.
        start_heading: the rest pose's heading [rad] (PTINTO.md section 7).
        sink: called with the rows in order as each pace or section is recorded (the rest
            row first), so that memory does not grow with the run; its time is left out
            of the wall and pace times.

    Returns:
        A RunResult with ``method: movements`` and status ``reached`` (every ``plan-to``
        and ``walk-to`` reached), ``completed`` (neither), ``paces_exhausted`` (a goal
        not reached after ``params.search.max_paces`` paces) or ``blocked``: a blocked
        section or pace ends the run, it never raises for one. Its trajectory holds every
        row, or with a ``sink`` the last one.

    Raises:
        MovementListError: a command that cannot run where it stands.
        StartError: the rest footprints at the start are not on one height.
    """
    check_sequence(commands)
    if not commands:
        raise MovementListError("<movements>: no commands")
    return _Runner(terrain, start_xy, params, progress, start_heading, sink).run(commands)


def knot_from_state(state: State, near: float | None = None):
    """The optimiser's start ``Knot`` of a six-supported state, with its yaw.

    B = Rz(yaw) Ry(pitch) Rx(roll) (pinocchio's RPY); the yaw is B's, in (-pi, pi], or
    with ``near`` [rad] the one of its values within pi of ``near`` (continuous with it).
    """
    from ptinto_opt.planners.optimiser import Knot

    roll, pitch, yaw = (float(v) for v in rpy_from_rot(np.asarray(state.body_rot)))
    if near is not None:
        yaw = near + wrap_angle(yaw - near)
    return Knot(np.array(state.body_pos, dtype=float), roll, pitch,
                np.array(state.feet_world, dtype=float), yaw)


class _Runner:
    """One run of a movement list: the rows so far (with a sink, the last one), the walker,
    the planner, counters."""

    def __init__(self, terrain, start_xy, params, progress, heading: float = 0.0,
                 sink: Callable[[Trajectory], None] | None = None) -> None:
        from ptinto_opt.planners.optimiser import PlannerParams  # deferred: casadi

        self.t0 = time.perf_counter()
        self.terrain = terrain
        self.params = PlannerParams() if params is None else params
        self.progress = progress
        start_xy = terrain.start_xy if start_xy is None else start_xy
        pose = start_pose(terrain, start_xy, PTINTO, heading)
        self.walker = Walker(terrain, PTINTO, start_xy, pose.floor_z, heading, pose)
        self.sink = sink
        self.sink_time = 0.0  # [s] what the sink took: export, not planning
        self.parts: list[Trajectory] = []
        self._record(self.walker.trajectory())  # the rest row: pace 1, raise, step 0
        self.last_pace = 0  # paces begun
        self.planner = None  # built at the first optimiser pace
        self.pace_time: dict[int, float] = {}
        self.impasse: list[tuple[int, int]] = []  # consecutive baseline paces stuck at once
        self.short = 0  # consecutive optimiser paces that advanced less than one Step
        self.yaw = float(heading)  # [rad] the body's yaw, continuous over the run
        self.counts = {"optimiser_paces": 0, "baseline_paces": 0, "rotating_paces": 0,
                       "sections": 0}

    # -- bookkeeping ---------------------------------------------------------------------
    def last_row(self) -> Trajectory:
        """The last recorded row, as a one-row Trajectory (where the next pace starts)."""
        part = self.parts[-1]
        return part.slice(len(part) - 1)

    def state(self) -> State:
        return self.last_row().state(0)

    def knot(self):
        """The optimiser's knot of the current state, its yaw continuous over the run."""
        return knot_from_state(self.state(), self.yaw)

    def _record(self, traj: Trajectory) -> None:
        """Keep ``traj``'s rows, or hand them to the sink and keep only the last (where
        the next pace starts)."""
        if self.sink is None:
            self.parts.append(traj)
            return
        t = time.perf_counter()
        self.sink(traj)
        # a copy of the last row: a view would keep the whole part
        self.parts = [Trajectory.concatenate([traj.slice(len(traj) - 1)])]
        self.sink_time += time.perf_counter() - t

    def _append(self, traj, pace: int, t_start: float, report: bool = True) -> None:
        self.pace_time[pace] = self.pace_time.get(pace, 0.0) + time.perf_counter() - t_start
        if len(traj):
            self._record(traj)
            self.yaw = self.knot().yaw
        if report and self.progress is not None:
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
        x, y = (float(v) for v in self.state().body_pos[:2])
        at = f"x = {x:.3f} m"
        if abs(wrap_angle(self.yaw)) > 1e-9 or any(isinstance(c, Rotate | Turn | WalkTo)
                                                   for c in commands):
            at = (f"({x:.3f} m, {y:.3f} m), heading "
                  f"{math.degrees(wrap_angle(self.yaw)):.1f} deg")
        if status is None:
            targets = [c for c in commands if isinstance(c, PlanTo | WalkTo)]
            if targets:
                status = "reached"
                last = targets[-1]
                goal = (f"target x >= {last.x_m:g} m" if isinstance(last, PlanTo)
                        else f"goal {goal_of(last.x_m, last.y_m, last.heading_deg).describe()}")
                reason = (f"all {done} commands ran; the last {last.name} {goal} "
                          f"({last.where}) was reached; the body centre ended at {at}")
            else:
                status = "completed"
                reason = f"all {done} commands ran; the body centre ended at {at}"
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
                         traj, time.perf_counter() - self.t0 - self.sink_time, times, extra)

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
        if isinstance(cmd, Turn | WalkTo):
            return self._steer(cmd)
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
        """A pace of ``walk`` (along the body's heading) or ``plan-to`` (along +x, the
        body keeping its heading)."""
        def intent_of(knot):
            from ptinto_opt.planners.optimiser.setting import STRAIGHT, Intent

            if knot.yaw == 0.0:
                return STRAIGHT
            if isinstance(cmd, PlanTo):
                return Intent((1.0, 0.0))
            return Intent((math.cos(knot.yaw), math.sin(knot.yaw)))

        out = self._plan_step(cmd, pace, intent_of, straight=True)
        if isinstance(out, str):
            return PaceEnd(float(self.state().body_pos[0]), blocked=out)
        return PaceEnd(float(out.end.body[0]), out.advance < STEP)

    def _plan_step(self, cmd: Command, pace: int, intent_of, straight: bool = False
                   ) -> Stepped | str:
        """Plan, certify and record one optimiser pace from the current state with the
        intent ``intent_of(knot)``; the pace, or why it could not be planned. ``straight``:
        a start turned by at most :data:`MAX_YAW` from +x counts as facing +x (the plain
        pace turns it back in its first state)."""
        from ptinto_opt.planners.optimiser.attempt import PaceRequest  # deferred: casadi

        t = time.perf_counter()
        self.last_pace = pace
        knot = self.knot()
        if straight and knot.yaw != 0.0 and abs(wrap_angle(knot.yaw)) <= MAX_YAW:
            knot = replace(knot, yaw=0.0)
        intent = intent_of(knot)
        self._planner()
        try:
            if intent.straight and knot.yaw == 0.0:  # the plain pace, as it always was
                plan = self.planner.plan_pace(pace, knot, self.last_row(),
                                              self.planner.first_solver)
            else:  # each of the planner's solvers in turn, as the optimiser's search does
                plan = self.planner.plan_request(pace, knot, self.last_row(),
                                                 PaceRequest(intent=intent))
        except NoSolutionFound as exc:
            self.pace_time[pace] = time.perf_counter() - t
            x, y = (float(v) for v in knot.body[:2])
            at = f"body x = {x:.3f} m" if knot.yaw == 0.0 else (
                f"body ({x:.3f} m, {y:.3f} m), heading "
                f"{math.degrees(wrap_angle(knot.yaw)):.1f} deg")
            return f"pace {pace} at {at} ({cmd.where}): {exc}"
        self.counts["optimiser_paces"] += 1
        self._append(plan.traj, pace, t)
        self.yaw = float(plan.end.yaw)  # the same rotation, continuous with the start
        return Stepped(knot, plan.end, plan.advance)

    def _steer(self, cmd: Turn | WalkTo) -> tuple[str, str] | None:
        """``turn`` and ``walk-to``: steered optimiser paces (:mod:`.steer`)."""
        def step(pace: int, intent_of) -> Stepped | str:
            return self._plan_step(cmd, pace, intent_of)

        first, start = self.last_pace + 1, self.knot()
        end: SteerEnd
        if isinstance(cmd, Turn):
            end = turn_in_place(step, first, start, math.radians(cmd.angle_deg),
                                DEFAULT_MAX_PACES, cmd.where)
        else:
            def take(node: FinalPace) -> None:  # reported by the search as it planned it
                self.last_pace = node.depth
                self.counts["optimiser_paces"] += 1
                self.pace_time[node.depth] = node.time
                self._append(node.rows, node.depth, time.perf_counter(), report=False)
                self.yaw = float(node.end.yaw)

            self._planner()
            end = walk_to(self.planner, start, self.last_row(), self.last_pace,
                          goal_of(cmd.x_m, cmd.y_m, cmd.heading_deg),
                          self.params.search.max_paces, cmd.where, self.progress, take)
        return None if end.status is None else (end.status, end.reason)

    def _planner(self):
        from ptinto_opt.planners.optimiser import PacePlanner  # deferred: casadi

        if self.planner is None:
            self.planner = PacePlanner(self.terrain, self.params)
        return self.planner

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
