"""Movement lists: a queue of movements run as one trajectory (``ptinto-opt run LIST``).

The paper's program let its users queue movements and change the floor; a movement list
is that queue as a text file (``docs/movement-lists.md``). One command a line; ``#``
starts a comment; blank lines are ignored::

    walk N                 N paces with the optimiser (N >= 1)
    baseline N [lift=CM]   N paces of the paper's stepwise method (lift: PTINTO.md s. 4)
    raise [lift=CM]        the paper's sections one at a time, baseline rules: raise
    progress               begins a pace and lifts the tripod whose turn it is; progress
    lower                  and lower need that tripod lifted; angles, height and every
    angles                 pace command need all six feet down
    height
    plan-to X              optimiser paces until the body centre x >= X [m]

:func:`parse_movements` turns the text into frozen :class:`Command` records and checks the
sequence statically (a tripod is lifted exactly between a ``raise`` and its ``lower``);
:func:`run_movements` executes them. Every mistake is a :class:`MovementListError`
``"FILE:LINE: message"`` raised before anything is computed.

Execution. The run is one trajectory from the rest pose at the start: pace numbers
continue across commands and the swing tripod alternates with them ({1,3,5} in pace 1).
``walk``, ``plan-to`` and ``raise`` begin paces; ``progress``, ``lower``, ``angles`` and
``height`` belong to the pace begun last (pace 1 if none was). ``angles`` turns the body
to the plane of the tripod that swung last (the next stance tripod; {2,4,6} before any
pace), as the baseline's pace does. An optimiser pace starts from the current state as a
:class:`~ptinto_opt.optimiser.densify.Knot` (roll and pitch of B = Ry(pitch) Rx(roll)) and
is certified by :meth:`PacePlanner.plan_pace` together with that state. Baseline paces and
sections run on a :class:`~ptinto_opt.baseline.stepwise.Walker` restarted from the current
state; the rows it records after its restart row are appended.

Ends. A blocked section or pace ends the run with status ``blocked`` and the reason (never
an exception): a baseline ``lower`` whose lifted leg exhausts its range, a baseline
impasse (two consecutive baseline paces whose progress hit a block before one Step), an
optimiser pace that cannot be planned and certified, or two consecutive optimiser paces
that advanced less than one Step. (A partial baseline ``angles`` section can leave B with a
small yaw, which a knot cannot hold: the optimiser pace turns it back in its first state,
certified with the rest; more than :data:`MAX_YAW` ends the run blocked.) A ``plan-to``
that has not reached its target after ``PlannerParams.max_paces`` paces ends the run as
``paces_exhausted``. When every command ran, the status is ``reached`` if the list has a
``plan-to`` (each was reached, the last one included) and otherwise ``completed``, a
status only movement lists use: the list was done and it named no goal.
"""

from __future__ import annotations

import argparse
import math
import re
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar

from .errors import MovementListError

# --- commands ------------------------------------------------------------------------


@dataclass(frozen=True)
class Command:
    """One line of a movement list: where it is (``source``, 1-based ``line``)."""

    source: str
    line: int
    name: ClassVar[str] = ""

    @property
    def where(self) -> str:
        return f"{self.source}:{self.line}"


@dataclass(frozen=True)
class Walk(Command):
    """``walk N``: N optimiser paces."""

    paces: int
    name: ClassVar[str] = "walk"


@dataclass(frozen=True)
class Baseline(Command):
    """``baseline N [lift=CM]``: N paces of the paper's method."""

    paces: int
    lift_cm: float | None = None
    name: ClassVar[str] = "baseline"


@dataclass(frozen=True)
class Raise(Command):
    """``raise [lift=CM]``: begin a pace and raise its swing tripod (baseline section 1)."""

    lift_cm: float | None = None
    name: ClassVar[str] = "raise"


@dataclass(frozen=True)
class Progress(Command):
    """``progress``: baseline section 2 on the lifted tripod."""

    name: ClassVar[str] = "progress"


@dataclass(frozen=True)
class Lower(Command):
    """``lower``: baseline section 3 on the lifted tripod."""

    name: ClassVar[str] = "lower"


@dataclass(frozen=True)
class Angles(Command):
    """``angles``: baseline section 4 (body parallel to the next stance tripod)."""

    name: ClassVar[str] = "angles"


@dataclass(frozen=True)
class Height(Command):
    """``height``: baseline section 5 (mean local foot z to -H)."""

    name: ClassVar[str] = "height"


@dataclass(frozen=True)
class PlanTo(Command):
    """``plan-to X``: optimiser paces until the body centre x >= X [m]."""

    x_m: float
    name: ClassVar[str] = "plan-to"


USAGE = {
    "walk": "walk N",
    "baseline": "baseline N [lift=CM]",
    "raise": "raise [lift=CM]",
    "progress": "progress",
    "lower": "lower",
    "angles": "angles",
    "height": "height",
    "plan-to": "plan-to X",
}
_CLASSES = {c.name: c for c in (Walk, Baseline, Raise, Progress, Lower, Angles, Height,
                                PlanTo)}
_POSITIONAL = {"walk": 1, "baseline": 1, "plan-to": 1}
_OPTIONS = {"baseline": ("lift",), "raise": ("lift",)}
_INT = re.compile(r"\+?\d+\Z")
_FLOAT = re.compile(r"[+-]?(\d+(\.\d*)?|\.\d+)([eE][+-]?\d+)?\Z")


# --- parsing -------------------------------------------------------------------------

def parse_movements(text: str, source: str = "<movements>") -> list[Command]:
    """The commands of a movement list, checked (see the module docstring).

    Raises:
        MovementListError: ``"SOURCE:LINE: message"`` for an unknown command, a wrong
            number of arguments, a bad value, a command that cannot run where it stands
            (:func:`check_sequence`), or a list without commands.
    """
    commands: list[Command] = []
    lines = text.splitlines()
    for no, raw in enumerate(lines, start=1):
        words = raw.split("#", 1)[0].split()
        if words:
            commands.append(_parse_line(words[0], words[1:], source, no))
    if not commands:
        raise MovementListError(f"{source}:{max(len(lines), 1)}: the movement list has no "
                                "commands")
    check_sequence(commands)
    return commands


def _parse_line(name: str, args: list[str], source: str, line: int) -> Command:
    def fail(message: str) -> MovementListError:
        return MovementListError(f"{source}:{line}: {message}")

    if name not in _CLASSES:
        raise fail(f"unknown command {name!r} (expected one of: {', '.join(USAGE)})")
    usage = USAGE[name]
    positional = [a for a in args if "=" not in a]
    options: dict[str, str] = {}
    for a in args:
        if "=" in a:
            key, value = a.split("=", 1)
            if key not in _OPTIONS.get(name, ()):
                raise fail(f"{name}: unknown option {a!r} (usage: {usage})")
            if key in options:
                raise fail(f"{name}: option {key} given twice")
            options[key] = value
    want = _POSITIONAL.get(name, 0)
    if len(positional) != want:
        s = "" if want == 1 else "s"
        raise fail(f"{name} takes {want} argument{s} (usage: {usage}), got "
                   f"{len(positional)}")
    fields: dict = {}
    if name in ("walk", "baseline"):
        tok = positional[0]
        if not _INT.match(tok) or int(tok) < 1:
            raise fail(f"{name}: N (paces) must be an integer >= 1, got {tok!r}")
        fields["paces"] = int(tok)
    if name == "plan-to":
        tok = positional[0]
        x = float(tok) if _FLOAT.match(tok) else math.nan
        if not math.isfinite(x):
            raise fail(f"plan-to: X (body centre x [m]) must be a finite number, got {tok!r}")
        fields["x_m"] = x
    if "lift" in options:
        tok = options["lift"]
        lift = float(tok) if _FLOAT.match(tok) else math.nan
        if not (math.isfinite(lift) and lift > 0):
            raise fail(f"{name}: lift (cm) must be a finite number > 0, got {tok!r}")
        fields["lift_cm"] = lift
    return _CLASSES[name](source, line, **fields)


def check_sequence(commands: Sequence[Command]) -> None:
    """Check that every command can run where it stands: ``progress`` and ``lower`` need
    the tripod of a ``raise`` lifted; every other command needs all six feet down."""
    lifted_at: int | None = None  # line of the raise whose tripod is up
    for c in commands:
        if type(c) not in _CLASSES.values():
            raise MovementListError(f"{c.where}: not a movement command: {c!r}")
        if isinstance(c, Progress | Lower):
            if lifted_at is None:
                raise MovementListError(f"{c.where}: {c.name}: no tripod is lifted; "
                                        "raise one first")
            if isinstance(c, Lower):
                lifted_at = None
        elif lifted_at is not None:
            what = ("a tripod is already lifted" if isinstance(c, Raise)
                    else "needs all six feet down, but a tripod is lifted")
            raise MovementListError(f"{c.where}: {c.name}: {what} (raise on line "
                                    f"{lifted_at}); lower it first")
        elif isinstance(c, Raise):
            lifted_at = c.line


# --- execution -----------------------------------------------------------------------

def run_movements(commands: Sequence[Command], terrain, start_xy: tuple[float, float]
                  | None = None, *, params=None,
                  progress: Callable[[int], None] | None = None):
    """Run the commands as one trajectory from the rest pose at ``start_xy``.

    Args:
        commands: from :func:`parse_movements` (checked again with :func:`check_sequence`).
        terrain: the ground.
        start_xy: the body centre's start [m]; default ``terrain.start_xy``.
        params: the optimiser's :class:`PlannerParams` (default ones).
        progress: called with the pace number after each pace or section.

    Returns:
        A :class:`~ptinto_opt.run.RunResult` with ``method: movements``; a blocked
        section or pace ends it (see the module docstring), it never raises for one.

    Raises:
        MovementListError: a command that cannot run where it stands.
        StartError: the rest footprints at the start are not on one height.
    """
    check_sequence(commands)
    if not commands:
        raise MovementListError("<movements>: no commands")
    return _Runner(terrain, start_xy, params, progress).run(commands)


MAX_YAW = math.radians(0.5)  # [rad] the most yaw an optimiser start may drop (half a Deg)


def knot_from_state(state):
    """The optimiser's start :class:`Knot` of a six-supported state, and the yaw it drops.

    B = Rz(yaw) Ry(pitch) Rx(roll) (pinocchio's RPY); a knot has roll and pitch only.
    The stepwise method's full ``angles`` section leaves yaw = 0 (its X has no y
    component), but a partial one (stopped by an inadmissible turn) leaves a little
    (< 0.1 deg on the random terrains); the pace then turns it back in its first state,
    and :meth:`PacePlanner.plan_pace` certifies that state together with ``state``.
    """
    import numpy as np
    import pinocchio as pin

    from .optimiser.densify import Knot

    roll, pitch, yaw = (float(v) for v in pin.rpy.matrixToRpy(np.asarray(state.body_rot)))
    knot = Knot(np.array(state.body_pos, dtype=float), roll, pitch,
                np.array(state.feet_world, dtype=float))
    return knot, yaw


class _Runner:
    def __init__(self, terrain, start_xy, params, progress) -> None:
        from .baseline.stepwise import Walker
        from .geometry import PTINTO
        from .ground import check_start
        from .optimiser.params import PlannerParams

        self.t0 = time.perf_counter()
        self.terrain = terrain
        self.params = PlannerParams() if params is None else params
        self.progress = progress
        start_xy = terrain.start_xy if start_xy is None else start_xy
        floor_z = check_start(terrain, start_xy)
        self.walker = Walker(terrain, PTINTO, start_xy, floor_z)
        self.parts = [self.walker.trajectory()]  # the rest row: pace 1, raise, step 0
        self.last_pace = 0  # paces begun
        self.planner = None  # built at the first optimiser pace
        self.pace_time: dict[int, float] = {}
        self.impasse: list[tuple[int, int]] = []  # consecutive baseline paces stuck at once
        self.short = 0  # consecutive optimiser paces that advanced less than one Step
        self.counts = {"optimiser_paces": 0, "baseline_paces": 0, "sections": 0}

    # -- bookkeeping ---------------------------------------------------------------------
    def last_row(self):
        """The last recorded row, as a one-row Trajectory (where the next pace starts)."""
        part = self.parts[-1]
        return part.slice(len(part) - 1)

    def state(self):
        return self.last_row().state(0)

    def _append(self, traj, pace: int, t_start: float) -> None:
        if len(traj):
            self.parts.append(traj)
        self.pace_time[pace] = self.pace_time.get(pace, 0.0) + time.perf_counter() - t_start
        if self.progress is not None:
            self.progress(pace)

    def _walker(self, pace: int):
        """The walker restarted from the current state, recording rows of ``pace``."""
        s = self.state()
        w = self.walker
        w.pace = pace
        w.restart_from(s.body_pos, s.body_rot, s.feet_world, s.supp, section=s.section)
        return w

    def _walker_rows(self):
        return self.walker.trajectory().slice(1)  # after the restart row

    # -- the run -------------------------------------------------------------------------
    def run(self, commands: Sequence[Command]):
        from .run import RunResult
        from .trajectory import Trajectory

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
            for _ in range(cmd.paces):
                stop = self._optimiser_pace(cmd)
                if stop is not None:
                    return stop
            return None
        if isinstance(cmd, PlanTo):
            done = 0
            while self.state().body_pos[0] < cmd.x_m:
                if done >= self.params.max_paces:
                    return ("paces_exhausted",
                            f"{cmd.where}: plan-to {cmd.x_m:g}: the body centre is at x = "
                            f"{self.state().body_pos[0]:.3f} m after {done} optimiser paces "
                            f"(at most {self.params.max_paces} per plan-to)")
                stop = self._optimiser_pace(cmd)
                if stop is not None:
                    return stop
                done += 1
            return None
        if isinstance(cmd, Baseline):
            for _ in range(cmd.paces):
                stop = self._baseline_pace(cmd)
                if stop is not None:
                    return stop
            return None
        return self._section(cmd)

    # -- the optimiser -------------------------------------------------------------------
    def _optimiser_pace(self, cmd: Command) -> tuple[str, str] | None:
        from .errors import NoSolutionFound
        from .geometry import STEP
        from .optimiser.planner import PacePlanner

        t = time.perf_counter()
        pace = self.last_pace = self.last_pace + 1
        state = self.state()
        knot, yaw = knot_from_state(state)
        if abs(yaw) > MAX_YAW:
            self.pace_time[pace] = time.perf_counter() - t
            return ("blocked",
                    f"pace {pace} at body x = {state.body_pos[0]:.3f} m ({cmd.where}): the "
                    f"body is turned by {math.degrees(yaw):.4f} deg about the vertical, more "
                    f"than the {math.degrees(MAX_YAW):g} deg an optimiser pace may turn it "
                    "back in its first step (its start has roll and pitch only)")
        if self.planner is None:
            self.planner = PacePlanner(self.terrain, self.params)
        try:
            plan = self.planner.plan_pace(pace, knot, self.last_row())
        except NoSolutionFound as exc:
            self.pace_time[pace] = time.perf_counter() - t
            return ("blocked", f"pace {pace} at body x = {knot.body[0]:.3f} m "
                               f"({cmd.where}): {exc}")
        self.counts["optimiser_paces"] += 1
        self._append(plan.traj, pace, t)
        self.short = self.short + 1 if plan.advance < STEP else 0
        if self.short >= 2:
            return ("blocked", f"pace {pace} at body x = {plan.end.body[0]:.3f} m "
                               f"({cmd.where}): two consecutive optimiser paces advanced "
                               "less than one Step")
        return None

    # -- the paper's method --------------------------------------------------------------
    def _baseline_pace(self, cmd: Baseline) -> tuple[str, str] | None:
        from .baseline.stepwise import one_pace
        from .geometry import TRIPODS

        t = time.perf_counter()
        pace = self.last_pace = self.last_pace + 1
        w = self._walker(pace)
        lift = None if cmd.lift_cm is None else cmd.lift_cm / 100.0
        stop = one_pace(w, TRIPODS[(pace - 1) % 2], lift, self.impasse)
        self.counts["baseline_paces"] += 1
        self._append(self._walker_rows(), pace, t)
        return None if stop is None else ("blocked", f"{stop} ({cmd.where})")

    def _section(self, cmd: Command) -> tuple[str, str] | None:
        from .baseline.stepwise import lower_blocked_reason
        from .geometry import TRIPODS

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
            _, leg = w.lower(swing)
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


# --- command line --------------------------------------------------------------------

def cmd_run(args: argparse.Namespace) -> int:
    from .cli import _check_out, _print_summary, _progress, _start
    from .fileio import read_text_file
    from .ground import load_terrain
    from .run import certify_and_export

    _check_out(args.out)
    path: Path = args.list
    text = read_text_file(path, "movement list", MovementListError)
    commands = parse_movements(text, str(path))
    terrain = load_terrain(args.terrain)
    result = run_movements(commands, terrain, _start(args, terrain),
                           progress=_progress(args.quiet, "movements"))
    if not args.quiet:
        print(file=sys.stderr)
    record = certify_and_export(result, terrain, args.out)
    _print_summary(record)
    print(f"  wrote {' and '.join(record['files'])}")
    return 0 if record["status"] != "check_failed" else 1


def register(sub) -> None:
    """Add ``ptinto-opt run LIST`` to the CLI's subparsers."""
    p = sub.add_parser("run", help="run a movement list (docs/movement-lists.md)")
    p.add_argument("list", metavar="LIST", type=Path,
                   help="movement list file (one command a line)")
    p.add_argument("--terrain", required=True,
                   help="paper | flat | random:SEED | FILE.csv (block heights in integer cm)")
    from .cli import finite_float

    p.add_argument("--start-x-m", type=finite_float, default=None,
                   help="start body centre x [m]")
    p.add_argument("--start-y-m", type=finite_float, default=None,
                   help="start body centre y [m]")
    p.add_argument("--out", required=True, type=Path, help="output directory")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    p.set_defaults(func=cmd_run)
