"""Animation of a trajectory (side view, 3-D, or a top view following the body) as GIF, or
MP4 when ffmpeg is available.

One figure and one set of artists are made; each frame only moves them (and, for GIF in
the side and 3-D views, only they are redrawn over a saved picture of the static scene).
"""

from __future__ import annotations

import math
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib import animation  # noqa: E402
from PIL import Image  # noqa: E402
from tqdm import tqdm  # noqa: E402

from ptinto_opt.errors import PtintoError  # noqa: E402
from ptinto_opt.input_limits import shown  # noqa: E402
from ptinto_opt.robot.trajectory import Trajectory  # noqa: E402
from ptinto_opt.terrain.ground import BLOCK, Terrain  # noqa: E402
from ptinto_opt.viz.draw import (  # noqa: E402
    COLORS,
    Robot2D,
    Robot3D,
    draw_height_map,
    draw_terrain_silhouette,
    height_norm,
    legend_handles,
    path_handles,
    set_equal_3d,
    terrain_3d,
)
from ptinto_opt.viz.output import atomic_path  # noqa: E402
from ptinto_opt.viz.paths import as_route, draw_route  # noqa: E402
from ptinto_opt.viz.scene import RobotFrame, robot_frames  # noqa: E402

VIEWS = ("side", "3d", "top")
TOP_HALF_WINDOW = 3.0  # [m] the top view's window: 6 m x 6 m about the body centre
MARGIN = 0.3  # [m] around everything the robot reaches
DPI = 80
GIF_COLOURS = 128


def frame_rows(n_rows: int, every: int | None = None, max_frames: int = 300) -> np.ndarray:
    """Rows to draw: every ``every``-th row (default: as needed), at most ``max_frames``,
    always including the first and the last row."""
    if n_rows <= 0:
        raise PtintoError("the trajectory has no rows to animate")
    if max_frames < 1:
        raise PtintoError(f"max_frames must be at least 1, got {max_frames}")
    if every is not None and every < 1:
        raise PtintoError(f"every must be at least 1, got {every}")
    if every is not None:
        rows = np.arange(0, n_rows, every)
        if rows[-1] != n_rows - 1:
            rows = np.append(rows, n_rows - 1)
        if len(rows) <= max_frames:
            return rows
    count = min(n_rows, max_frames)
    return np.unique(np.round(np.linspace(0, n_rows - 1, count)).astype(int))


def _writer(out: Path, fps: int):
    suffix = out.suffix.lower()
    if suffix == ".gif":
        return None  # written by _write_gif
    if suffix == ".mp4":
        if not animation.writers.is_available("ffmpeg"):
            raise PtintoError(f"{out}: writing .mp4 needs ffmpeg, which is not installed; "
                              "use a .gif output instead")
        return animation.FFMpegWriter(fps=fps)
    raise PtintoError(f"{out}: unsupported animation format {out.suffix!r} "
                      "(use .gif, or .mp4 with ffmpeg)")


@dataclass
class AnimationScene:
    """One figure of an animation and how to draw a frame on it.

    Attributes:
        fig, ax: the figure and its axes.
        robot: the robot's artists (:class:`Robot2D` or :class:`Robot3D`).
        title: the figure's title.
        draw: moves the robot (and, for ``top``, the window) to a frame.
        blit: the scene behind the robot is the same in every frame (side, 3-D), so GIF
            frames redraw only the robot; False for ``top``, whose window moves.
    """

    fig: object
    ax: object
    robot: object
    title: object
    draw: Callable[[RobotFrame], None]
    blit: bool


def animation_scene(traj: Trajectory, terrain: Terrain, frames: list[RobotFrame],
                    view: str = "side", route: np.ndarray | None = None) -> AnimationScene:
    """The figure of :func:`render_animation` for ``frames`` (the caller closes
    ``scene.fig``)."""
    if view not in VIEWS:
        raise PtintoError(f"unknown animation view {view!r} (expected one of "
                          f"{', '.join(VIEWS)})")
    route = None if route is None else as_route(route)
    pts = np.concatenate([f.all_points() for f in frames])
    lo, hi = pts.min(axis=0) - MARGIN, pts.max(axis=0) + MARGIN
    zlim = (min(-0.05, float(pts[:, 2].min()) - 0.05), float(pts[:, 2].max()) + 0.15)
    norm = height_norm(terrain)
    blit = True

    if view == "side":
        width, height = float(hi[0] - lo[0]), zlim[1] - zlim[0]
        ax_w = float(np.clip(2.0 * width, 7.0, 14.5))  # axes size [in], equal scaling
        ax_h = ax_w * height / width
        fig_w, fig_h = ax_w + 1.3, ax_h + 1.9
        fig = plt.figure(figsize=(fig_w, fig_h), dpi=DPI)
        ax = fig.add_axes((0.9 / fig_w, 1.15 / fig_h, ax_w / fig_w, ax_h / fig_h))
        draw_terrain_silhouette(ax, terrain, "side", (lo[0], hi[0]),
                                (float(pts[:, 1].min()), float(pts[:, 1].max())), norm)
        robot = Robot2D(ax, "side")
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(*zlim)
        ax.set_aspect("equal", adjustable="box")
        ax.set_xlabel("x [m]  (forward)")
        ax.set_ylabel("z [m]")
        ax.grid(True, lw=0.3, alpha=0.5)
        fig.legend(handles=legend_handles()[:7], loc="lower center", ncol=4, fontsize=8,
                   frameon=False)
        label = "side view (X-Z, looking along +y)"
    elif view == "top":
        fig, ax, robot = _top_scene(traj, terrain, frames, norm, route)
        blit = False
        label = f"top view (X-Y), {2 * TOP_HALF_WINDOW:g} m about the body"
    else:
        fig = plt.figure(figsize=(10.0, 8.0), dpi=DPI)
        ax = fig.add_axes((0.0, 0.02, 1.0, 0.88), projection="3d")
        ax.computed_zorder = False
        xlim, ylim = (float(lo[0]), float(hi[0])), (float(lo[1]), float(hi[1]))
        terrain_3d(ax, terrain, xlim, ylim, norm)
        robot = Robot3D(ax)
        set_equal_3d(ax, xlim, ylim, (0.0, zlim[1]), zoom=1.1)
        ax.view_init(elev=22, azim=-58)
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.set_zlabel("z [m]")
        handles = legend_handles()
        fig.legend(handles=handles[:7] + handles[8:9], loc="lower center",  # + the CoM
                   ncol=4, fontsize=8, frameon=False)
        label = "3-D view"
    title = fig.suptitle("", fontsize=11)

    def draw(frame: RobotFrame) -> None:
        robot.update(frame)
        x, y, z = frame.body_pos
        if not blit:  # the window follows the body
            ax.set_xlim(x - TOP_HALF_WINDOW, x + TOP_HALF_WINDOW)
            ax.set_ylim(y - TOP_HALF_WINDOW, y + TOP_HALF_WINDOW)
        title.set_text(f"PTinto on '{terrain.name}', {label}: pace {frame.pace}, "
                       f"section {frame.section}, step {frame.row} of {len(traj) - 1} "
                       f"(t = {frame.t_s:.1f} s)\nbody centre x = {x:.3f} m, "
                       f"y = {y:.3f} m, z = {z:.3f} m, heading "
                       f"{shown(math.degrees(frame.heading), '.1f')} deg; crosses mark "
                       "supported feet")

    return AnimationScene(fig, ax, robot, title, draw, blit)


def _top_scene(traj, terrain, frames, norm, route):
    """The top view's figure: the blocks the window passes over, the body path, the route,
    the robot with its support polygon and heading (the limits are set per frame)."""
    fig = plt.figure(figsize=(8.8, 8.6), dpi=DPI)
    ax = fig.add_axes((0.09, 0.16, 0.82, 0.75))
    centres = np.array([f.body_pos[:2] for f in frames])
    window = tuple((float(centres[:, k].min()) - TOP_HALF_WINDOW - BLOCK,
                    float(centres[:, k].max()) + TOP_HALF_WINDOW + BLOCK) for k in (0, 1))
    draw_height_map(ax, terrain, norm, window)
    ax.plot(traj.body_pos[:, 0], traj.body_pos[:, 1], color=COLORS["heading"], lw=1.0,
            alpha=0.6, zorder=2)
    if route is not None:
        draw_route(ax, route, COLORS["route"])
    robot = Robot2D(ax, "top", leg_labels=True)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("x [m]  (forward)")
    ax.set_ylabel("y [m]  (left)")
    ax.grid(True, lw=0.3, alpha=0.5)
    handles = legend_handles()
    fig.legend(handles=handles[:9] + handles[10:] + path_handles(route is not None),
               loc="lower center", ncol=4, fontsize=8, frameon=False)
    return fig, ax, robot


def render_animation(traj: Trajectory, terrain: Terrain, out: Path, fps: int = 10,
                     every: int | None = None, view: str = "side", max_frames: int = 300,
                     progress: bool = True, route: np.ndarray | None = None) -> Path:
    """Animate ``traj`` on ``terrain`` into ``out`` (.gif; .mp4 with ffmpeg).

    Args:
        fps: frames per second of the file.
        every: draw every ``every``-th row (default: spread ``max_frames`` over the run).
        view: ``side`` (X-Z, looking along +y), ``3d``, or ``top`` (X-Y, a window of
            6 m x 6 m centred on the body in every frame).
        max_frames: at most this many frames (rows are subsampled further if needed).
        progress: show a tqdm progress bar on stderr.
        route: an (n, 2) polyline of world points [m], dashed on the top view.
    """
    out = Path(out)
    if view not in VIEWS:
        raise PtintoError(f"unknown animation view {view!r} (expected one of "
                          f"{', '.join(VIEWS)})")
    if fps < 1:
        raise PtintoError(f"fps must be at least 1, got {fps}")
    writer = _writer(out, fps)
    rows = frame_rows(len(traj), every, max_frames)
    frames = robot_frames(traj, rows)
    scene = animation_scene(traj, terrain, frames, view, route)
    try:
        with atomic_path(out) as tmp, tqdm(total=len(frames), disable=not progress,
                                            file=sys.stderr, unit="frame",
                                            desc=f"rendering {out.name}") as bar:
            if writer is None:
                _write_gif(scene, frames, tmp, fps, bar)
            else:
                with writer.saving(scene.fig, str(tmp), dpi=DPI):
                    for frame in frames:
                        scene.draw(frame)
                        writer.grab_frame()
                        bar.update(1)
    finally:
        plt.close(scene.fig)
    return out


def _write_gif(scene: AnimationScene, frames, path: Path, fps: int, bar) -> None:
    """Render the frames into one GIF. Where the scene allows (``scene.blit``), by
    blitting: the static scene (axes, terrain) is drawn once, each frame only redraws the
    robot and the title on a copy of it; else (the top view's moving window) each frame is
    drawn whole. Frames share one palette, so the GIF stores only what changes."""
    fig, ax, artists, title = scene.fig, scene.ax, scene.robot.artists(), scene.title
    canvas = fig.canvas
    background = None
    if scene.blit:
        for a in artists:
            a.set_visible(False)
        title.set_visible(False)
        canvas.draw()
        background = canvas.copy_from_bbox(fig.bbox)
        for a in artists:
            a.set_visible(True)
        title.set_visible(True)
    palette = None
    images = []
    for frame in frames:
        scene.draw(frame)
        if background is None:
            canvas.draw()
        else:
            canvas.restore_region(background)
            for a in artists:
                if hasattr(a, "do_3d_projection"):  # 3-D collections project first
                    a.do_3d_projection()
                ax.draw_artist(a)
            fig.draw_artist(title)
        rgb = Image.fromarray(np.asarray(canvas.buffer_rgba())[..., :3])
        if palette is None:
            palette = rgb.quantize(colors=GIF_COLOURS)
        images.append(rgb.quantize(palette=palette, dither=Image.Dither.NONE))
        bar.update(1)
    images[0].save(path, format="GIF", save_all=True, append_images=images[1:],
                   duration=max(1, round(1000 / fps)), loop=0)
