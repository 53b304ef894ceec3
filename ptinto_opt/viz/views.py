"""Four views of one recorded state: front (Y-Z), side (X-Z), top (X-Y, with the body path
and the route) and 3-D; the ground forces on the feet as arrows in all four where the
trajectory has them.

As in the paper's program, every supported foot carries a small black cross. All views are
to scale (one metre is the same length on every axis of a panel).
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ptinto_opt.errors import PtintoError  # noqa: E402
from ptinto_opt.input_limits import shown  # noqa: E402
from ptinto_opt.robot.trajectory import Trajectory  # noqa: E402
from ptinto_opt.terrain.ground import Terrain  # noqa: E402
from ptinto_opt.viz.draw import (  # noqa: E402
    COLORS,
    Robot2D,
    Robot3D,
    draw_foot_floors,
    draw_height_map,
    draw_terrain_silhouette,
    height_norm,
    legend_handles,
    path_handles,
    set_equal_3d,
    terrain_3d,
)
from ptinto_opt.viz.forces import draw_force_arrows, draw_force_arrows_3d, force_handle  # noqa: E402
from ptinto_opt.viz.output import save_figure  # noqa: E402
from ptinto_opt.viz.paths import as_route, draw_route  # noqa: E402
from ptinto_opt.viz.scene import RobotFrame, robot_frames  # noqa: E402

HALF_WINDOW = 1.5  # [m] half-size of the horizontal window about the body centre
HEAD_ROOM = 0.15  # [m] above the robot's highest point


def row_for_pace(traj: Trajectory, pace: int) -> int:
    """The last row of pace ``pace`` (the state at the end of that pace)."""
    idx = np.nonzero(np.asarray(traj.pace) == int(pace))[0]
    if len(idx) == 0:
        raise PtintoError(f"pace {pace} is not in the trajectory (paces "
                          f"{int(np.min(traj.pace))}..{int(np.max(traj.pace))})")
    return int(idx[-1])


def _check_row(traj: Trajectory, row: int) -> int:
    n = len(traj)
    if not -n <= int(row) < n:
        raise PtintoError(f"row {row} is not in the trajectory (rows 0..{n - 1})")
    return int(row) % n


def frame_title(frame: RobotFrame, terrain: Terrain, n_rows: int) -> str:
    x, y, z = frame.body_pos
    return (f"PTinto on terrain '{terrain.name}': pace {frame.pace}, section "
            f"{frame.section}, step {frame.row} of {n_rows - 1} (t = {frame.t_s:.1f} s)\n"
            f"body centre at x = {x:.3f} m, y = {y:.3f} m, z = {z:.3f} m, heading "
            f"{shown(math.degrees(frame.heading), '.1f')} deg")


def render_views(traj: Trajectory, terrain: Terrain, row: int, out: Path,
                 loads=None, route: np.ndarray | None = None) -> Path:
    """Front, side, top and 3-D views of the robot at ``row``, as one PNG at ``out``; the
    centre of mass and the margin with ``loads``' payload where given; ``route``, an
    (n, 2) polyline of world points [m], dashed on the top view where given."""
    fig = views_figure(traj, terrain, row, loads, route)
    try:
        return save_figure(fig, out)
    finally:
        plt.close(fig)


def views_figure(traj: Trajectory, terrain: Terrain, row: int, loads=None,
                 route: np.ndarray | None = None):
    """The figure of :func:`render_views` (axes: front, side, top, 3-D); the caller
    closes it."""
    row = _check_row(traj, row)
    route = None if route is None else as_route(route)
    frame = robot_frames(traj, [row], loads=loads)[0]
    norm = height_norm(terrain)
    pts = frame.all_points()
    cx, cy = frame.body_pos[:2]
    xlim = (cx - HALF_WINDOW, cx + HALF_WINDOW)
    ylim = (cy - HALF_WINDOW, cy + HALF_WINDOW)
    zlim = (min(-0.05, float(pts[:, 2].min()) - 0.05), float(pts[:, 2].max()) + HEAD_ROOM)
    x_band = (float(pts[:, 0].min()), float(pts[:, 0].max()))
    y_band = (float(pts[:, 1].min()), float(pts[:, 1].max()))

    fig = plt.figure(figsize=(15, 11.5))
    gs = fig.add_gridspec(2, 2, height_ratios=(1.0, 1.45), hspace=0.18, wspace=0.12,
                          left=0.05, right=0.97, top=0.91, bottom=0.1)
    try:
        ax_front = fig.add_subplot(gs[0, 0])
        ax_side = fig.add_subplot(gs[0, 1])
        ax_top = fig.add_subplot(gs[1, 0])
        ax_3d = fig.add_subplot(gs[1, 1], projection="3d")

        draw_terrain_silhouette(ax_front, terrain, "front", ylim, x_band, norm)
        draw_foot_floors(ax_front, terrain, frame.legs.foot, "front")
        Robot2D(ax_front, "front").update(frame)
        ax_front.set_xlim(ylim[1], ylim[0])  # looking along +x: +y is on the left
        ax_front.set_ylim(*zlim)
        ax_front.set_title("front view (Y-Z, looking along +x; blocks under the robot)")
        ax_front.set_xlabel("y [m]  (+y to the left)")
        ax_front.set_ylabel("z [m]")

        draw_terrain_silhouette(ax_side, terrain, "side", xlim, y_band, norm)
        draw_foot_floors(ax_side, terrain, frame.legs.foot, "side")
        Robot2D(ax_side, "side").update(frame)
        ax_side.set_xlim(*xlim)
        ax_side.set_ylim(*zlim)
        ax_side.set_title("side view (X-Z, looking along +y; blocks under the robot)")
        ax_side.set_xlabel("x [m]  (forward)")
        ax_side.set_ylabel("z [m]")

        mesh = draw_height_map(ax_top, terrain, norm)
        # The whole run's body path (the window is about the body, on or off the grid).
        ax_top.plot(traj.body_pos[:, 0], traj.body_pos[:, 1], color=COLORS["heading"],
                    lw=1.0, alpha=0.6, zorder=2)
        if route is not None:
            draw_route(ax_top, route, COLORS["route"])
        top = Robot2D(ax_top, "top", leg_labels=True)
        top.update(frame)
        ax_top.set_xlim(*xlim)
        ax_top.set_ylim(*ylim)
        ax_top.set_title(f"top view (X-Y), legs numbered; {top.margin_text(frame)}")
        ax_top.set_xlabel("x [m]  (forward)")
        ax_top.set_ylabel("y [m]  (left)")
        cbar = fig.colorbar(mesh, ax=ax_top, fraction=0.04, pad=0.02)
        cbar.set_label("block height [cm]")

        ax_3d.computed_zorder = False
        terrain_3d(ax_3d, terrain, xlim, ylim, norm)
        Robot3D(ax_3d).update(frame)
        set_equal_3d(ax_3d, xlim, ylim, (0.0, zlim[1]), zoom=1.15)
        ax_3d.view_init(elev=22, azim=-58)
        ax_3d.set_title("3-D view (blocks near the robot)")
        ax_3d.set_xlabel("x [m]")
        ax_3d.set_ylabel("y [m]")
        ax_3d.set_zlabel("z [m]")

        for ax in (ax_front, ax_side, ax_top):
            ax.set_aspect("equal", adjustable="box")
            ax.grid(True, lw=0.3, alpha=0.5)
        if traj.has_statics:
            for ax, plane in ((ax_front, "front"), (ax_side, "side"), (ax_top, "top")):
                draw_force_arrows(ax, plane, frame.legs.foot, traj.foot_force[row],
                                  frame.supp)
            draw_force_arrows_3d(ax_3d, frame.legs.foot, traj.foot_force[row], frame.supp)

        fig.suptitle(frame_title(frame, terrain, len(traj)), fontsize=13)
        handles = (legend_handles() + path_handles(route is not None)
                   + ([force_handle()] if traj.has_statics else []))
        fig.legend(handles=handles, loc="lower center", ncol=5, fontsize=9, frameon=False)
    except BaseException:
        plt.close(fig)
        raise
    return fig
