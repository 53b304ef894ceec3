"""Animation of a trajectory (side view or 3-D) as GIF, or MP4 when ffmpeg is available.

One figure and one set of artists are made; each frame only moves them (and, for GIF,
only they are redrawn over a saved picture of the static scene).
"""

from __future__ import annotations

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib import animation  # noqa: E402
from PIL import Image  # noqa: E402
from tqdm import tqdm  # noqa: E402

from ..errors import PtintoError  # noqa: E402
from ..ground import Terrain  # noqa: E402
from ..trajectory import Trajectory  # noqa: E402
from .draw import (  # noqa: E402
    Robot2D,
    Robot3D,
    draw_terrain_silhouette,
    height_norm,
    legend_handles,
    set_equal_3d,
    terrain_3d,
)
from .output import atomic_path  # noqa: E402
from .scene import robot_frames  # noqa: E402

VIEWS = ("side", "3d")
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


def render_animation(traj: Trajectory, terrain: Terrain, out: Path, fps: int = 10,
                     every: int | None = None, view: str = "side", max_frames: int = 300,
                     progress: bool = True) -> Path:
    """Animate ``traj`` on ``terrain`` into ``out`` (.gif; .mp4 with ffmpeg).

    Args:
        fps: frames per second of the file.
        every: draw every ``every``-th row (default: spread ``max_frames`` over the run).
        view: ``side`` (X-Z, looking along +y) or ``3d``.
        max_frames: at most this many frames (rows are subsampled further if needed).
        progress: show a tqdm progress bar on stderr.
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
    pts = np.concatenate([f.all_points() for f in frames])
    lo, hi = pts.min(axis=0) - MARGIN, pts.max(axis=0) + MARGIN
    zlim = (min(-0.05, float(pts[:, 2].min()) - 0.05), float(pts[:, 2].max()) + 0.15)
    norm = height_norm(terrain)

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
        fig.legend(handles=legend_handles()[:7] + legend_handles()[-1:], loc="lower center",
                   ncol=4, fontsize=8, frameon=False)
        label = "3-D view"
    title = fig.suptitle("", fontsize=11)

    def draw(frame) -> None:
        robot.update(frame)
        x, y, z = frame.body_pos
        title.set_text(f"PTinto on '{terrain.name}', {label}: pace {frame.pace}, "
                       f"section {frame.section}, step {frame.row} of {len(traj) - 1} "
                       f"(t = {frame.t_s:.1f} s)\nbody centre x = {x:.3f} m, "
                       f"y = {y:.3f} m, z = {z:.3f} m; crosses mark supported feet")

    try:
        with atomic_path(out) as tmp, tqdm(total=len(frames), disable=not progress,
                                            file=sys.stderr, unit="frame",
                                            desc=f"rendering {out.name}") as bar:
            if writer is None:
                _write_gif(fig, ax, robot.artists(), title, frames, draw, tmp, fps, bar)
            else:
                with writer.saving(fig, str(tmp), dpi=DPI):
                    for frame in frames:
                        draw(frame)
                        writer.grab_frame()
                        bar.update(1)
    finally:
        plt.close(fig)
    return out


def _write_gif(fig, ax, artists, title, frames, draw, path: Path, fps: int, bar) -> None:
    """Render by blitting: the static scene (axes, terrain) is drawn once, each frame only
    redraws the robot and the title on a copy of it. Frames share one palette, so the GIF
    stores only what changes."""
    canvas = fig.canvas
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
        draw(frame)
        canvas.restore_region(background)
        for a in artists:
            if hasattr(a, "do_3d_projection"):  # 3-D collections project before drawing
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
