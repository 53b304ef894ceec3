"""The overview picture of a run on a survey: the blocks hillshaded (matplotlib's
LightSource; the lowest ground, and all of a level survey, neutral grey), blocks without
a foothold tinted, the route, the body path and the footholds; north up, axes in map
metres."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.colors import (  # noqa: E402
    LightSource,
    LinearSegmentedColormap,
    ListedColormap,
)

from ptinto_opt.terrain.grid import BLOCK, Terrain  # noqa: E402
from ptinto_opt.viz.draw import COLORS, NO_FOOTHOLD  # noqa: E402

MAX_SIDE_PX = 2400  # the picture's longer side [px] at most
GROUND_GREY = 0.62  # the lowest ground's colour (every channel), the whole of a level one
_EARTH = plt.get_cmap("gist_earth")
# Relative height: neutral grey at the lowest ground through gist_earth's upper tones to
# its white. A level survey is the lowest ground everywhere (matplotlib normalises a
# constant surface to 0), so it shows grey, shaded like any flat part of the surface.
RELIEF = LinearSegmentedColormap.from_list(
    "relief", [(GROUND_GREY,) * 3, _EARTH(0.6)[:3], _EARTH(0.8)[:3], _EARTH(0.97)[:3]])


def draw_overview(terrain: Terrain, body_xy: np.ndarray, footholds_xy: np.ndarray,
                  route_xy: np.ndarray | None, out: str | Path) -> Path:
    """Write the overview PNG of a survey run to ``out``.

    Args:
        terrain: a survey (its ``georef`` gives the map frame).
        body_xy: the body centre's path, local (N, 2) [m].
        footholds_xy: the supported footholds, local (M, 2) [m].
        route_xy: the route, local (K, 2) [m], or None.
        out: the PNG's path.

    Returns:
        ``out``.
    """
    e0, n0 = terrain.georef.origin_m if terrain.georef is not None else (0.0, 0.0)
    rows, cols = terrain.heights_cm.shape
    stride = max(1, int(np.ceil(max(rows, cols) / MAX_SIDE_PX)))  # a large survey, thinned
    z = terrain.heights[::stride, ::stride].T  # rows of the image: northing
    extent = (e0, e0 + rows * BLOCK, n0, n0 + cols * BLOCK)
    fig, ax = plt.subplots(figsize=(8, 8 * max(0.3, min(3.0, cols / max(rows, 1)))))
    ls = LightSource(azdeg=315, altdeg=45)
    shade = ls.shade(z, cmap=RELIEF, vert_exag=3.0, blend_mode="soft",
                     dx=BLOCK * stride, dy=BLOCK * stride)
    ax.imshow(shade, origin="lower", extent=extent, interpolation="nearest", zorder=0)
    if terrain.no_foothold is not None and terrain.no_foothold.any():
        m = terrain.no_foothold[::stride, ::stride].T.astype(float)
        ax.imshow(np.ma.masked_equal(m, 0.0), origin="lower", extent=extent, alpha=0.6,
                  cmap=ListedColormap([NO_FOOTHOLD]), interpolation="nearest", zorder=1)
    if route_xy is not None and len(route_xy):
        ax.plot(route_xy[:, 0] + e0, route_xy[:, 1] + n0, "--", color=COLORS["route"],
                lw=1.4, label="route", zorder=2)
    if len(body_xy):
        ax.plot(body_xy[:, 0] + e0, body_xy[:, 1] + n0, color=COLORS["body"], lw=1.6,
                label="body path", zorder=3)
        ax.plot(body_xy[0, 0] + e0, body_xy[0, 1] + n0, "o", color="white", mec="black",
                label="start", zorder=4)
        ax.plot(body_xy[-1, 0] + e0, body_xy[-1, 1] + n0, "s", color="white", mec="black",
                label="end", zorder=4)
    if len(footholds_xy):
        ax.plot(footholds_xy[:, 0] + e0, footholds_xy[:, 1] + n0, ".", ms=3,
                color=COLORS["foot"], label="footholds", zorder=3)
    ax.plot([], [], "s", color=NO_FOOTHOLD, alpha=0.6, label="no foothold")
    ax.set_aspect("equal")
    ax.set_xlim(extent[0], extent[1])
    ax.set_ylim(extent[2], extent[3])
    ax.ticklabel_format(useOffset=False, style="plain")
    crs = terrain.georef.crs if terrain.georef is not None else "local"
    ax.set_xlabel(f"easting [m] ({crs if len(crs) < 30 else 'map CRS'})")
    ax.set_ylabel("northing [m] (north up)")
    ax.set_title(f"{Path(terrain.name).name}: {rows} x {cols} blocks of 50 cm")
    ax.legend(loc="upper right", fontsize=8, framealpha=0.85)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return Path(out)
