"""``ptinto-opt check``: a trajectory CSV against the invariants (exit 1 when one breaks)."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..ground import load_terrain
from ..trajectory import read_csv
from .options import TERRAIN_HELP, input_trajectory


def cmd_check(args: argparse.Namespace) -> int:
    from ..checker import check_trajectory  # deferred: pinocchio

    terrain = load_terrain(args.terrain)
    traj = read_csv(input_trajectory(args.trajectory))
    report = check_trajectory(traj, terrain)
    for problem in report.problems:
        print(problem)
    verdict = "all invariants hold" if report.ok else f"{len(report.problems)} broken"
    print(f"{args.trajectory}: {report.rows} rows, {verdict}; minimum static stability "
          f"margin {report.min_margin_m * 100:.2f} cm at row {report.margin_row}")
    return 0 if report.ok else 1


def register(sub) -> None:
    p = sub.add_parser("check", help="check a trajectory CSV against PTINTO.md section 5")
    p.add_argument("trajectory", type=Path)
    p.add_argument("--terrain", required=True, help=TERRAIN_HELP)
    p.set_defaults(func=cmd_check)
