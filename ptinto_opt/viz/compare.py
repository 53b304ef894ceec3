"""Figures comparing runs: :func:`plot_comparison` writes ``compare_paths.png`` (body
path over the terrain, headings, routes), ``compare_strides.png``, ``compare_margins.png``,
``compare_angles.png`` (the part of each Table I range used) and, where the runs carry
their statics, ``compare_forces.png``.
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ptinto_opt.errors import PtintoError  # noqa: E402
from ptinto_opt.robot.geometry import PTINTO  # noqa: E402
from ptinto_opt.robot.trajectory import STEPS_PER_SECOND, Trajectory  # noqa: E402
from ptinto_opt.runs.metrics import pace_advances  # noqa: E402
from ptinto_opt.terrain.ground import BLOCK, Terrain  # noqa: E402
from ptinto_opt.viz.draw import TERRAIN_CMAP, draw_height_map, height_norm  # noqa: E402
from ptinto_opt.viz.forces import plot_compare_forces  # noqa: E402
from ptinto_opt.viz.output import save_figure  # noqa: E402
from ptinto_opt.viz.paths import (  # noqa: E402
    ARROW_TURN,
    arrow_length,
    arrow_spacing,
    as_route,
    cover,
    draw_heading_arrows,
    draw_route,
)
from ptinto_opt.viz.stability import stability_margins  # noqa: E402

ANGLE_NAMES = ("A1", "A2", "A3")
ANGLE_MEANINGS = ("leg-plane rotation", "femur from the edge", "knee interior angle")


def _colours(names: list[str]) -> dict[str, tuple]:
    cmap = plt.get_cmap("tab10")
    return {name: cmap(k % 10) for k, name in enumerate(names)}


def paths_figure(runs, terrain, colours, routes=None):
    """The body path figure (height profile above, path over the blocks below; heading
    arrows along each path, each method's route dashed where ``routes`` has one); the
    caller closes it."""
    routes = {name: as_route(r, f"route of {name}") for name, r in (routes or {}).items()
              if r is not None}
    first = next(iter(runs.values()))
    y0 = float(first.body_pos[0, 1])
    rows, cols = terrain.heights_cm.shape
    edges = np.arange(rows + 1) * BLOCK
    xy = np.concatenate([t.body_pos[:, :2] for t in runs.values()]
                        + [r for r in routes.values()])
    xs = xy[:, 0]
    xlim = (min(0.0, xs.min() - 0.5), max(edges[-1], xs.max() + 0.5))
    # Across: the grid, widened where a path or route leaves it (the plane there is ground).
    ylim = cover(0.0, cols * BLOCK, xy[:, 1], 0.5)
    arrow = arrow_length(xlim, ylim)
    # The block column under the start line; when the line runs along a block boundary
    # (the paper's y = 2.5 m does), the columns on both sides.
    j = int(np.floor(y0 / BLOCK))
    columns = [j - 1, j] if abs(y0 / BLOCK - round(y0 / BLOCK)) < 1e-9 else [j]

    fig, (ax_z, ax_y) = plt.subplots(2, 1, figsize=(12, 12.5), height_ratios=(0.75, 1.35),
                                     layout="constrained")
    try:
        for k, jj in enumerate(columns):
            profile = (terrain.heights_cm[:, jj] if 0 <= jj < cols else np.zeros(rows)) / 100
            ax_z.stairs(profile, edges, fill=True, color=TERRAIN_CMAP(0.45 + 0.35 * k),
                        alpha=0.6, label=f"block heights at y = {jj * BLOCK:.2f}.."
                                         f"{(jj + 1) * BLOCK:.2f} m (start line y = "
                                         f"{y0:.2f} m)")
            ax_z.stairs(profile, edges, color="#6b4a1f", lw=1.0)
        for name, t in runs.items():
            ax_z.plot(t.body_pos[:, 0], t.body_pos[:, 2], color=colours[name], lw=1.6,
                      label=f"{name}: body centre")
        ax_z.axhline(PTINTO.body_height, color="0.5", ls=":", lw=1,
                     label=f"rest height over Z = 0 ({100 * PTINTO.body_height:.2f} cm)")
        ax_z.axvline(terrain.goal_x, color="k", ls="--", lw=1, label="goal line")
        ax_z.set_xlim(*xlim)
        ax_z.set_ylim(0.0, max(1.6, float(np.max([t.body_pos[:, 2].max()
                                                    for t in runs.values()])) + 0.1))
        ax_z.set_xlabel("x [m]  (forward)")
        ax_z.set_ylabel("z [m]")
        ax_z.set_title("Body centre height along the walk, over the block profile")
        ax_z.legend(fontsize=8, loc="center left")
        ax_z.grid(True, lw=0.3, alpha=0.5)

        norm = height_norm(terrain)
        mesh = draw_height_map(ax_y, terrain, norm)
        for name, t in runs.items():
            ax_y.plot(t.body_pos[:, 0], t.body_pos[:, 1], color=colours[name], lw=2.0,
                      label=f"{name}: body centre, {t.body_pos[-1, 0] - t.body_pos[0, 0]:.2f}"
                            " m forward")
            ax_y.plot(t.body_pos[-1, 0], t.body_pos[-1, 1], marker="o", ms=7,
                      color=colours[name], mec="black")
            draw_heading_arrows(ax_y, t, colours[name], arrow)
            if name in routes:
                draw_route(ax_y, routes[name], colours[name], label=f"{name}: route")
        ax_y.plot(first.body_pos[0, 0], first.body_pos[0, 1], marker="s", ms=8, color="w",
                  mec="black", ls="none", label="start")
        ax_y.axvline(terrain.goal_x, color="k", ls="--", lw=1, label="goal line")
        ax_y.set_xlim(*xlim)
        ax_y.set_ylim(*ylim)
        ax_y.set_aspect("equal", adjustable="box")
        ax_y.set_xlabel("x [m]  (forward)")
        ax_y.set_ylabel("y [m]  (left)")
        ax_y.set_title(f"Body centre path seen from above (terrain '{terrain.name}', "
                       f"dots: end of run, arrows: heading every {arrow_spacing(arrow):.2g} m "
                       f"or {math.degrees(ARROW_TURN):g} deg of turn)")
        ax_y.legend(fontsize=8, loc="upper left")
        fig.colorbar(mesh, ax=ax_y, fraction=0.03, pad=0.02).set_label("block height [cm]")
    except BaseException:
        plt.close(fig)
        raise
    return fig


def _plot_paths(runs, terrain, colours, out: Path, routes=None) -> Path:
    fig = paths_figure(runs, terrain, colours, routes)
    try:
        return save_figure(fig, out)
    finally:
        plt.close(fig)


def _plot_strides(runs, colours, out: Path) -> Path:
    strides = {name: 100.0 * pace_advances(t) for name, t in runs.items()}
    n_paces = max(len(s) for s in strides.values())
    bars = n_paces <= 30  # beyond that, grouped bars get too thin: one line per method
    width = 0.8 / len(runs)
    fig, ax = plt.subplots(figsize=(float(np.clip(0.35 * n_paces * len(runs) + 3, 8, 16)), 5))
    try:
        for k, (name, s) in enumerate(strides.items()):
            paces = np.arange(1, len(s) + 1)
            label = (f"{name}: {len(s)} paces, mean {s.mean():.1f} cm, "
                     f"total {s.sum():.1f} cm")
            if bars:
                ax.bar(paces + (k - (len(runs) - 1) / 2) * width, s, width=width,
                       color=colours[name], label=label)
            else:
                ax.plot(paces, s, color=colours[name], marker="o", ms=3, lw=1.2,
                        label=label)
        ax.axhline(0.0, color="k", lw=0.8)
        top = max([float(np.max(v)) for v in strides.values()] + [1.0])
        ax.set_ylim(top=1.3 * top)
        ax.set_xlabel("pace")
        ax.set_ylabel("stride: body x advance in the pace [cm]")
        ax.set_title("Stride per pace (x at the end of the pace minus x at the end of the "
                     "previous one)")
        if bars:
            ax.set_xticks(np.arange(1, n_paces + 1))
        ax.legend(fontsize=8)
        ax.grid(True, axis="y", lw=0.3, alpha=0.5)
        fig.tight_layout()
        return save_figure(fig, out)
    finally:
        plt.close(fig)


def _plot_margins(runs, colours, out: Path) -> Path:
    fig, ax = plt.subplots(figsize=(12, 5))
    try:
        for name, t in runs.items():
            m = 100.0 * stability_margins(t)
            ts = np.arange(len(t)) / STEPS_PER_SECOND
            finite = np.isfinite(m)
            label = f"{name}: min {np.min(m[finite]):.1f} cm" if finite.any() else name
            if not finite.all():
                label += f" ({np.count_nonzero(~finite)} rows without a support polygon)"
            ax.plot(ts, np.where(finite, m, np.nan), color=colours[name], lw=1.2,
                    label=label)
        ax.axhline(0.0, color="k", lw=1.0)
        ax.text(0.005, 0.02, "below 0: centre of mass outside the support polygon",
                transform=ax.transAxes, fontsize=8, color="0.3")
        ax.set_xlabel(f"time t [s]  (row / {STEPS_PER_SECOND:g}: one row is one motor "
                      "step of at most 1 cm or 1 deg)")
        ax.set_ylabel("stability margin [cm]")
        ax.set_title("Static stability margin: horizontal distance from the centre of mass "
                     "to the nearest edge of the supported feet's convex hull (+ inside)")
        ax.legend(fontsize=8)
        ax.grid(True, lw=0.3, alpha=0.5)
        fig.tight_layout()
        return save_figure(fig, out)
    finally:
        plt.close(fig)


def _plot_angles(runs, colours, out: Path) -> Path:
    names = list(runs)
    groups = ["all legs"] + [f"leg {k}" for k in range(1, 7)]
    n = len(names)
    height = 0.8 / n
    fig, axes = plt.subplots(1, 3, figsize=(15, 1.2 + 0.28 * n * len(groups)), sharey=True)
    try:
        lo_tab, hi_tab = np.degrees(PTINTO.angle_min), np.degrees(PTINTO.angle_max)
        rest = np.degrees(PTINTO.rest_angles)
        for a, ax in enumerate(axes):
            ax.axvspan(lo_tab[a], hi_tab[a], color="0.9", zorder=0,
                       label="Table I range")
            ax.axvline(rest[a], color="0.4", ls=":", lw=1, label="rest")
            used_lo, used_hi = lo_tab[a], hi_tab[a]
            for k, name in enumerate(names):
                deg = np.degrees(runs[name].angles[:, :, a])  # (N, 6)
                lo = np.concatenate([[deg.min()], deg.min(axis=0)])
                hi = np.concatenate([[deg.max()], deg.max(axis=0)])
                used_lo, used_hi = min(used_lo, lo.min()), max(used_hi, hi.max())
                ypos = np.arange(len(groups)) + (k - (n - 1) / 2) * height
                ax.barh(ypos, hi - lo, left=lo, height=height * 0.9, color=colours[name],
                        label=name if a == 0 else None, zorder=2)
                share = (hi[0] - lo[0]) / (hi_tab[a] - lo_tab[a])
                outside = lo[0] < lo_tab[a] - 1e-6 or hi[0] > hi_tab[a] + 1e-6
                ax.text(hi[0] + 0.4, ypos[0], f"{100 * share:.0f}%"
                        + (" OUTSIDE Table I" if outside else ""), va="center", fontsize=7,
                        zorder=3, color="red" if outside else "black")
            pad = 0.12 * (hi_tab[a] - lo_tab[a])
            ax.set_xlim(used_lo - pad, used_hi + pad)
            ax.set_title(f"{ANGLE_NAMES[a]} ({ANGLE_MEANINGS[a]}), Table I "
                         f"{lo_tab[a]:g}..{hi_tab[a]:g} deg", fontsize=10)
            ax.set_xlabel(f"{ANGLE_NAMES[a]} [deg]")
            ax.grid(True, axis="x", lw=0.3, alpha=0.5)
        axes[0].set_yticks(np.arange(len(groups)), groups)
        axes[0].invert_yaxis()
        handles, labels = axes[0].get_legend_handles_labels()
        fig.legend(handles, labels, loc="lower center", ncol=min(6, n + 2), fontsize=8,
                   frameon=False)
        fig.suptitle("Angle ranges used (min..max over the run; % of the Table I range "
                     "used by all legs together)")
        fig.tight_layout(rect=(0, 0.07, 1, 1))
        return save_figure(fig, out)
    finally:
        plt.close(fig)


def plot_comparison(runs: dict[str, Trajectory], terrain: Terrain, out_dir: Path,
                    cost_of_transport: dict[str, float | None] | None = None,
                    routes: dict[str, np.ndarray] | None = None) -> list[Path]:
    """Write the comparison figures of ``runs`` (method name -> trajectory) to ``out_dir``.

    Returns the paths written: paths, strides, margins, angles, and the actuator loads
    and work (``compare_forces.png``, with ``cost_of_transport`` per method where given)
    where every run carries its statics. ``routes`` (method name -> (n, 2) world points
    [m]) are drawn dashed on the path plot in the method's colour.
    """
    if not runs:
        raise PtintoError("nothing to compare: no runs given")
    empty = [name for name, t in runs.items() if len(t) == 0]
    if empty:
        raise PtintoError(f"cannot compare empty trajectories: {', '.join(empty)}")
    stray = sorted(set(routes or {}) - set(runs))
    if stray:
        raise PtintoError(f"routes given for runs not compared: {', '.join(stray)}")
    out_dir = Path(out_dir)
    colours = _colours(list(runs))
    written = [
        _plot_paths(runs, terrain, colours, out_dir / "compare_paths.png", routes),
        _plot_strides(runs, colours, out_dir / "compare_strides.png"),
        _plot_margins(runs, colours, out_dir / "compare_margins.png"),
        _plot_angles(runs, colours, out_dir / "compare_angles.png"),
    ]
    if all(t.has_statics for t in runs.values()):
        written.append(plot_compare_forces(runs, colours, out_dir / "compare_forces.png",
                                           cost_of_transport))
    return written
