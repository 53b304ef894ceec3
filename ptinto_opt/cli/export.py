"""``ptinto-opt export``: a trajectory CSV as an MCAP file of ROS 2 messages (Foxglove, a
robot stack; docs/foxglove.md), and ``--mcap`` of ``plan`` and ``compare``."""

from __future__ import annotations

import argparse
from pathlib import Path

from ptinto_opt.cli.options import (
    TERRAIN_HELP,
    add_import_options,
    check_out_file,
    input_trajectory,
)
from ptinto_opt.cli.survey import terrain_of
from ptinto_opt.ros.mcap import McapReport, require_ros, write_mcap

MCAP_NAME = "trajectory.mcap"  # beside a run's trajectory.csv


def add_mcap_option(p: argparse.ArgumentParser) -> None:
    """``--mcap``: also write DIR/trajectory.mcap beside each certified trajectory.csv."""
    p.add_argument("--mcap", action="store_true",
                   help=f"also write {MCAP_NAME} (ROS 2 messages, for Foxglove or a robot "
                        "stack) beside each certified trajectory.csv; needs "
                        "pip install 'ptinto-opt[ros]'")


def check_mcap(args: argparse.Namespace) -> None:
    """Refuse ``--mcap`` (one line, how to install them) where the packages are missing,
    before anything is planned."""
    if getattr(args, "mcap", False):
        require_ros()


def mcap_beside(run_dir: Path, record: dict, terrain) -> McapReport | None:
    """Write ``run_dir``/trajectory.mcap from its trajectory.csv; nothing for a run the
    checker refused (``record``'s status ``check_failed``: no plan to hand over)."""
    if record.get("status") == "check_failed":
        return None
    return write_mcap(run_dir / "trajectory.csv", terrain, run_dir / MCAP_NAME)


def describe(report: McapReport, where: Path) -> str:
    """One line: the file and what it holds."""
    topics = ", ".join(f"{topic} {n}" for topic, n in report.counts.items())
    return (f"wrote {where}: {sum(report.counts.values())} messages ({topics}); metadata "
            f"{', '.join(report.metadata)}")


def cmd_export(args: argparse.Namespace) -> int:
    require_ros()
    check_out_file(args.out)
    terrain = terrain_of(args)
    report = write_mcap(input_trajectory(args.trajectory), terrain, args.out)
    print(describe(report, args.out))
    return 0


def register(sub) -> None:
    p = sub.add_parser("export", help="a trajectory CSV as an MCAP file of ROS 2 messages "
                                      "(Foxglove, a robot stack)")
    p.add_argument("trajectory", type=Path)
    p.add_argument("--terrain", required=True, help=TERRAIN_HELP)
    add_import_options(p)
    p.add_argument("--out", required=True, type=Path, help="the MCAP file to write")
    p.set_defaults(func=cmd_export)
