"""``ptinto-opt plan``: plan with the optimiser (certified by the checker)."""

from __future__ import annotations

import argparse
import sys

from ptinto_opt.cli.export import add_mcap_option, check_mcap, describe, mcap_beside
from ptinto_opt.cli.options import (
    add_goal_options,
    add_run_options,
    check_paces,
    end_progress,
    finite_float,
    goal_of,
    loads_of,
    progress,
    report_run,
    start_heading,
    start_xy,
)
from ptinto_opt.cli.survey import terrain_of, write_survey_outputs
from ptinto_opt.errors import PtintoError
from ptinto_opt.planners.optimiser.params import (
    OBJECTIVES,
    Formulation,
    Limits,
    PlannerParams,
    Routing,
)
from ptinto_opt.runs.export import stream_and_export
from ptinto_opt.runs.result import RunResult


def add_optimiser_options(p: argparse.ArgumentParser) -> None:
    """``--max-actuator-force-n`` and ``--objective`` (PTINTO.md section 8), and
    ``--no-routes``."""
    p.add_argument("--max-actuator-force-n", type=finite_float, default=None, metavar="F",
                   help="bound |F| of every hip and knee actuator force of every exported "
                        "state [N] (default: none)")
    p.add_argument("--no-routes", action="store_true",
                   help="walk straight at the goal: no route around what it cannot climb "
                        "(as the frontier measures crossing)")
    p.add_argument("--objective", choices=OBJECTIVES, default="progress",
                   help="progress: the longest certified paces (default); work: the same, "
                        "less the actuators' work")


def planner_params(args: argparse.Namespace) -> PlannerParams:
    """The optimiser's parameters the options ask for (the loads, a force bound, the
    objective), checked."""
    bound = args.max_actuator_force_n
    if bound is not None and not bound > 0:
        raise PtintoError(f"--max-actuator-force-n must be positive, got {bound:g}")
    work = args.objective == "work"
    return PlannerParams(formulation=Formulation(statics=work,
                                                 objective=args.objective),
                         limits=Limits(max_actuator_force=bound),
                         routing=Routing(routes=not getattr(args, "no_routes", False)),
                         loads=loads_of(args))


def run_optimiser(args: argparse.Namespace, terrain, quiet: bool, params: PlannerParams,
                  sink=None, start: tuple[float, float] | None = None) -> RunResult:
    """Plan ``terrain`` with the optimiser and ``params`` (its final rows to ``sink`` as
    it goes) from ``start`` (default: the checked start of ``args``)."""
    from ptinto_opt.planners.optimiser import plan, prepare  # deferred: casadi
    from ptinto_opt.planners.optimiser.course import LineCourse
    from ptinto_opt.planners.optimiser.planner import make_course

    def note() -> None:
        if not quiet:
            print("ptinto-opt: compiling the optimiser's evaluations for this machine "
                  "(once, a few minutes)", file=sys.stderr)

    if start is None:
        start = start_xy(args, terrain)  # checked before the compile it may need
    goal, heading = goal_of(args, terrain, start), start_heading(args)
    course, _ = make_course(terrain, start, goal, params)
    prepare(params, on_compile=note,
            navigation=heading != 0.0 or not isinstance(course, LineCourse))
    result = plan(terrain, start_xy=start, max_paces=args.paces, params=params,
                  progress=progress(quiet, "optimiser"), sink=sink, goal=goal,
                  start_heading=heading)
    end_progress(quiet)
    return result


def cmd_plan(args: argparse.Namespace) -> int:
    check_paces(args)
    check_mcap(args)
    params = planner_params(args)  # a bad value before the terrain is read
    terrain = terrain_of(args)
    written = []

    def also(stage, record: dict) -> None:  # --mcap, in the output set before it lands
        write_survey_outputs(stage, record, terrain)
        if args.mcap:
            written.append(mcap_beside(stage, record, terrain))

    # Streamed: rows are certified and written as they become final (flat memory).
    record = stream_and_export(
        lambda sink: run_optimiser(args, terrain, args.quiet, params, sink), terrain,
        args.out, params.loads, then=also)
    code = report_run(record)
    for report in written:
        print("  " + (describe(report, args.out / report.path.name) if report else
                      "no trajectory.mcap: the checker refused the trajectory"))
    return code


def register(sub) -> None:
    p = sub.add_parser("plan", help="plan with the optimiser (certified by the checker)")
    add_run_options(p)
    add_goal_options(p)
    add_optimiser_options(p)
    add_mcap_option(p)
    p.set_defaults(func=cmd_plan)
