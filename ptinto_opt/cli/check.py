"""``ptinto-opt check``: a trajectory CSV against the invariants (exit 1 when one breaks),
and against PTINTO.md section 8's checks where it has statics columns."""

from __future__ import annotations

import argparse
from pathlib import Path

from ptinto_opt.cli.options import (
    TERRAIN_HELP,
    add_import_options,
    add_load_options,
    beside,
    input_trajectory,
    loads_of,
)
from ptinto_opt.cli.survey import terrain_of
from ptinto_opt.robot.trajectory import read_csv
from ptinto_opt.statics.loads import Loads, loads_from_summary


def cmd_check(args: argparse.Namespace) -> int:
    from ptinto_opt.verify.checker import check_trajectory  # deferred: pinocchio

    terrain = terrain_of(args)
    path = input_trajectory(args.trajectory)
    traj = read_csv(path)
    record = beside(path) if traj.has_statics else None
    found = None if record is None else loads_from_summary(record, source=str(
        path.parent / "summary.json"))
    loads = loads_of(args, found)
    work = record.get("actuator_work_J") if record is not None else None
    work = float(work) if isinstance(work, (int, float)) else None  # loads play no part
    report = check_trajectory(traj, terrain, loads=loads, work_j=work)
    for problem in report.problems:
        print(problem)
    verdict = "all invariants hold" if report.ok else f"{len(report.problems)} broken"
    print(f"{args.trajectory}: {report.rows} rows, {verdict}; minimum static stability "
          f"margin {report.min_margin_m * 100:.2f} cm at row {report.margin_row}")
    if traj.has_statics:
        print(statics_line(traj, loads, work))
    return 0 if report.ok else 1


def statics_line(traj, loads: Loads, work: float | None) -> str:
    """What the statics columns say: the loads used, peaks and work."""
    from ptinto_opt.statics.checks import recorded_work

    at = ",".join(f"{v:g}" for v in loads.payload_at)
    against = "" if work is None else f" (summary: {work:.1f} J)"
    return (f"statics (payload {loads.payload_kg:g} kg at {at} m, mu {loads.mu:g}): peak hip "
            f"force {abs(traj.hip_force).max():.1f} N, peak knee force "
            f"{abs(traj.knee_force).max():.1f} N, peak A1 torque "
            f"{abs(traj.a1_torque).max():.1f} N m, actuator work "
            f"{recorded_work(traj):.1f} J{against}")


def register(sub) -> None:
    p = sub.add_parser("check", help="check a trajectory CSV against PTINTO.md section 5 "
                                     "(and section 8's statics where it has them)")
    p.add_argument("trajectory", type=Path)
    p.add_argument("--terrain", required=True, help=TERRAIN_HELP)
    add_import_options(p)
    add_load_options(p, defaults=False)
    p.set_defaults(func=cmd_check)
