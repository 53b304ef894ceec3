"""A trajectory CSV for the viewer: the columns of PTINTO.md section 6, optionally followed
by the statics columns of section 8, whose foot forces the viewer draws as arrows.

The section-6 part is parsed by :func:`ptinto_opt.trajectory.parse_csv_text` (every check
of :func:`ptinto_opt.trajectory.read_csv`); the statics part is only checked for finite
numbers.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import TrajectoryFormatError
from ..fileio import read_text_file
from ..geometry import LEG_NAMES
from ..trajectory import COLUMNS, Trajectory, parse_csv_text

STATICS_COLS = ["fx_{j}_N", "fy_{j}_N", "fz_{j}_N", "tau_a1_{j}_Nm", "hip_force_{j}_N",
                "knee_force_{j}_N"]
STATICS_COLUMNS = [c.format(j=leg) for leg in LEG_NAMES for c in STATICS_COLS]


def read_show_csv(path: str | Path) -> tuple[Trajectory, np.ndarray | None]:
    """The trajectory of ``path`` and its foot forces [N], (N, 6, 3) in the world frame,
    or None when the file has no statics columns."""
    text = read_text_file(path, "trajectory file", TrajectoryFormatError)
    return parse_show_csv(text, str(path))


def parse_show_csv(text: str, source: str = "<trajectory>"
                   ) -> tuple[Trajectory, np.ndarray | None]:
    """:func:`read_show_csv` of a text."""
    lines = text.splitlines()
    header = [h.strip() for h in lines[0].split(",")] if lines else []
    if header != COLUMNS + STATICS_COLUMNS:  # no statics: section 6 alone, or an error
        return parse_csv_text(text, source), None
    n = len(COLUMNS)
    base, extra = [lines[0].split(",")[:n]], []
    for r, line in enumerate(lines[1:], start=2):
        if not line.strip():
            base.append([""])  # kept, so that the parser's line numbers stay the file's
            continue
        fields = line.split(",")
        if len(fields) != len(header):
            raise TrajectoryFormatError(f"{source}: line {r}: {len(fields)} fields, expected "
                                        f"{len(header)}")
        base.append(fields[:n])
        extra.append((r, fields[n:]))
    traj = parse_csv_text("\n".join(",".join(f) for f in base) + "\n", source)
    values = np.empty((len(extra), len(STATICS_COLUMNS)))
    for k, (r, fields) in enumerate(extra):
        for c, cell in enumerate(fields):
            try:
                v = float(cell)
            except ValueError:
                v = np.nan
            if not np.isfinite(v):
                raise TrajectoryFormatError(f"{source}: line {r}, column {n + c + 1} "
                                            f"({STATICS_COLUMNS[c]}): {cell!r} is not a "
                                            "finite number")
            values[k, c] = v
    forces = values.reshape(-1, 6, len(STATICS_COLS))[:, :, :3]
    return traj, forces
