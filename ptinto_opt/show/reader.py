"""A trajectory CSV for the viewer: :func:`ptinto_opt.robot.trajectory.read_csv` (section 6's
columns, with section 8's or without), and the foot forces the viewer draws as arrows."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ptinto_opt.robot.trajectory import Trajectory, read_csv


def read_show_csv(path: str | Path) -> tuple[Trajectory, np.ndarray | None]:
    """The trajectory of ``path`` and its foot forces [N], (N, 6, 3) in the world frame,
    or None when the file has no statics columns."""
    traj = read_csv(path)
    return traj, traj.foot_force if traj.has_statics else None
