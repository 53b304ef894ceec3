"""The body's way over the plane, seen from above: heading arrows along the body path, a
route (the planner's polyline) dashed, and axis limits that cover both where they leave the
block grid (the plane outside it is ground, PTINTO.md section 3).
"""

from __future__ import annotations

import math

import numpy as np

from ptinto_opt.errors import PtintoError
from ptinto_opt.robot.frames import heading
from ptinto_opt.robot.trajectory import Trajectory
from ptinto_opt.terrain.ground import MAX_COORD_M

ARROW_SPACING = 0.5  # [m] of body path between heading arrows
ARROW_TURN = math.radians(20.0)  # ... or this much turning since the last arrow
ARROW_LENGTH = 0.2  # [m] least drawn length of a heading arrow ...
ARROW_SHARE = 0.025  # ... else this share of the plot's larger span


def arrow_length(xlim: tuple[float, float], ylim: tuple[float, float]) -> float:
    """A heading arrow's length [m] in a plot of these limits: visible on long runs."""
    return max(ARROW_LENGTH, ARROW_SHARE * max(xlim[1] - xlim[0], ylim[1] - ylim[0]))


def arrow_spacing(length: float) -> float:
    """Body path [m] between heading arrows of ``length``: 0.5 m, or 2.5 lengths."""
    return max(ARROW_SPACING, 2.5 * length)


def heading_rows(traj: Trajectory, spacing: float = ARROW_SPACING,
                 turn: float = ARROW_TURN) -> np.ndarray:
    """Rows to mark with a heading arrow: the first row, then pace ends at least
    ``spacing`` of horizontal body path [m] or ``turn`` of heading [rad] after the last
    mark, and the last row."""
    n = len(traj)
    if n == 0:
        return np.zeros(0, dtype=int)
    pace = np.asarray(traj.pace)
    ends = np.nonzero(np.append(pace[1:] != pace[:-1], True))[0]
    steps = np.linalg.norm(np.diff(traj.body_pos[:, :2], axis=0), axis=1)
    length = np.concatenate([[0.0], np.cumsum(steps)])
    psi = heading(traj.body_rot)
    rows = [0]
    for r in ends:
        dpsi = abs(math.remainder(float(psi[r] - psi[rows[-1]]), math.tau))
        if r > rows[-1] and (length[r] - length[rows[-1]] >= spacing - 1e-9 or dpsi >= turn):
            rows.append(int(r))
    if rows[-1] != n - 1:
        rows.append(n - 1)
    return np.asarray(rows, dtype=int)


def draw_heading_arrows(ax, traj: Trajectory, colour, length: float = ARROW_LENGTH,
                        rows: np.ndarray | None = None):
    """Small arrows (``length`` [m], to scale) along the heading at ``rows`` (default
    :func:`heading_rows` :func:`arrow_spacing` apart), from the body centre; returns the
    quiver."""
    if rows is None:
        rows = heading_rows(traj, spacing=arrow_spacing(length))
    rows = np.asarray(rows, dtype=int)
    psi = heading(traj.body_rot[rows])
    xy = traj.body_pos[rows, :2]
    return ax.quiver(xy[:, 0], xy[:, 1], length * np.cos(psi), length * np.sin(psi),
                     color=colour, angles="xy", scale_units="xy", scale=1.0, width=0.004,
                     headwidth=4.0, headlength=4.5, headaxislength=4.0, edgecolor="black",
                     linewidth=0.4, zorder=6)


def as_route(route, source: str = "route") -> np.ndarray:
    """A route as an (n, 2) float array of world points [m] (n >= 1, finite, within the
    coordinate limit); a
    :class:`~ptinto_opt.errors.PtintoError` naming ``source`` otherwise."""
    try:
        arr = np.asarray(route, dtype=float)
    except (TypeError, ValueError):
        raise PtintoError(f"{source}: a route must be a list of [x, y] pairs in metres"
                          ) from None
    if arr.ndim != 2 or arr.shape[1] != 2 or len(arr) == 0:
        raise PtintoError(f"{source}: a route must be a non-empty list of [x, y] pairs in "
                          f"metres, got an array of shape {arr.shape}")
    if not np.all(np.isfinite(arr)) or np.abs(arr).max() > MAX_COORD_M:
        raise PtintoError(f"{source}: a route point is not finite or beyond the coordinate "
                          f"limit of +-{MAX_COORD_M:g} m")
    return arr


def draw_route(ax, route: np.ndarray, colour, label: str | None = "route"):
    """The route as a dashed polyline in ``colour`` with a dot at each of its points;
    returns the line."""
    route = as_route(route)
    (line,) = ax.plot(route[:, 0], route[:, 1], color=colour, ls="--", lw=1.5,
                      marker=".", ms=5, label=label, zorder=5)
    return line


def cover(lo: float, hi: float, values: np.ndarray, pad: float) -> tuple[float, float]:
    """The range (lo, hi), widened to ``values`` +- ``pad`` on each side that any of them
    leaves; unchanged where all lie inside."""
    values = np.asarray(values, dtype=float)
    if values.size == 0:
        return lo, hi
    vmin, vmax = float(values.min()), float(values.max())
    return (lo if vmin >= lo else vmin - pad), (hi if vmax <= hi else vmax + pad)
