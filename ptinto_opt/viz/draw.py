"""Drawing primitives: colours, the robot as reusable artists (2-D views and 3-D), terrain.

Every artist is created once and moved with ``update(frame)``, so an animation reuses one
figure. Lengths are metres; block heights are shown in cm (the terrain files' unit).
"""

from __future__ import annotations

import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import PatchCollection  # noqa: E402
from matplotlib.colors import ListedColormap, Normalize, to_rgba  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.patches import FancyArrow, Patch, Polygon, Rectangle  # noqa: E402
from mpl_toolkits.mplot3d.art3d import Poly3DCollection  # noqa: E402

from ptinto_opt.terrain.ground import BLOCK, Terrain  # noqa: E402
from ptinto_opt.viz.scene import RobotFrame  # noqa: E402
from ptinto_opt.viz.stability import support_hull, support_margin  # noqa: E402

COLORS = {
    "body": "#404040",
    "body_fill": "#b8b8b8",
    "femur": "#1f5fbf",
    "tibia": "#2e8b3a",
    "hip": "#d62728",
    "knee": "#ff8c00",
    "foot": "#202020",
    "cross": "black",
    "com": "#e6007e",
    "support": "#008b8b",
    "floor_mark": "#3b2a10",
    "heading": "#5a2d82",
    "route": "#0b3d91",
}
HEADING_ARROW = 0.45  # [m] the top view's heading arrow
LEG_PARTS = (  # (colour key, start point, end point, label, line width)
    ("femur", "v1", "knee", "femur V1-K", 2.4),
    ("tibia", "knee", "foot", "tibia K-F", 2.4),
    ("hip", "v2", "knee", "hip actuator V2-K", 1.3),
    ("knee", "s", "t", "knee actuator S-T", 1.3),
)
# Axes (world coordinate indices) of the 2-D views; the front view looks along +x, so
# +y points to the viewer's left (callers invert that axis).
PLANES = {"front": (1, 2), "side": (0, 2), "top": (0, 1)}

TERRAIN_CMAP = ListedColormap(plt.get_cmap("YlOrBr")(np.linspace(0.0, 0.72, 256)),
                              name="ptinto_blocks")


def height_norm(terrain: Terrain) -> Normalize:
    """Colour scale of block heights [cm]: 0 .. max(20, highest block)."""
    return Normalize(0.0, max(20.0, float(terrain.heights_cm.max())))


def _segments(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """NaN-separated polyline through the segments a[k]-b[k], ((3 k), 3)."""
    nan = np.full_like(a, np.nan)
    return np.stack([a, b, nan], axis=1).reshape(-1, a.shape[-1])


def body_edges(frame: RobotFrame) -> np.ndarray:
    """The prism's 18 edges as one NaN-separated polyline, (n, 3)."""
    top = np.vstack([frame.body_top, frame.body_top[:1]])
    bot = np.vstack([frame.body_bottom, frame.body_bottom[:1]])
    nan = np.full((1, 3), np.nan)
    return np.vstack([top, nan, bot, nan, _segments(frame.body_top, frame.body_bottom)])


def legend_handles() -> list:
    """Proxy artists naming every element the views draw."""
    h = [Patch(facecolor=COLORS["body_fill"], edgecolor=COLORS["body"],
               label="body (hexagonal prism)")]
    h += [Line2D([], [], color=COLORS[key], lw=lw, label=label)
          for key, _, _, label, lw in LEG_PARTS]
    h += [Line2D([], [], ls="none", marker="o", ms=4, color=COLORS["foot"], label="foot F"),
          Line2D([], [], ls="none", marker="x", ms=8, mew=2, color=COLORS["cross"],
                 label="supported foot (cross)"),
          Patch(facecolor=COLORS["support"], alpha=0.25, edgecolor=COLORS["support"],
                ls="--", label="support polygon"),
          Line2D([], [], ls="none", marker="*", ms=12, color=COLORS["com"], mec="black",
                 label="centre of mass"),
          Line2D([], [], color=COLORS["floor_mark"], lw=2.2,
                 label="block top under each foot (front/side)"),
          Line2D([], [], color=COLORS["heading"], lw=2.0, marker=">", ms=7,
                 label="heading (top)")]
    return h


def path_handles(route: bool) -> list:
    """Proxy artists for the body path and, where drawn, the route (top views)."""
    h = [Line2D([], [], color=COLORS["heading"], lw=1.0, alpha=0.6, label="body path (top)")]
    if route:
        h.append(Line2D([], [], color=COLORS["route"], ls="--", lw=1.5, marker=".", ms=5,
                        label="route (top)"))
    return h


class Robot2D:
    """The robot projected on one of the planes of :data:`PLANES`."""

    def __init__(self, ax, plane: str, leg_labels: bool = False):
        self.ax = ax
        self.plane = plane
        self.ij = list(PLANES[plane])
        self.fill = Polygon(np.zeros((3, 2)), closed=True, fc=COLORS["body_fill"],
                            ec="none", alpha=0.8, zorder=4)
        ax.add_patch(self.fill)
        (self.edges,) = ax.plot([], [], color=COLORS["body"], lw=1.2, zorder=5)
        # Seen from above the femur and tibia are the highest parts: the actuators go under.
        thin_z = 5.5 if plane == "top" else 7
        self.parts = {key: ax.plot([], [], color=COLORS[key], lw=lw, solid_capstyle="round",
                                   zorder=6 if lw > 2 else thin_z)[0]
                      for key, _, _, _, lw in LEG_PARTS}
        (self.feet,) = ax.plot([], [], ls="none", marker="o", ms=3.5, color=COLORS["foot"],
                               zorder=8)
        (self.crosses,) = ax.plot([], [], ls="none", marker="x", ms=8, mew=2,
                                  color=COLORS["cross"], zorder=9)
        self.support = None
        self.com = None
        self.labels: list = []
        if plane == "top":
            self.support = Polygon(np.zeros((3, 2)), closed=True, fc=COLORS["support"],
                                   alpha=0.25, ec=COLORS["support"], ls="--", lw=1.5,
                                   zorder=3)
            ax.add_patch(self.support)
            (self.com,) = ax.plot([], [], ls="none", marker="*", ms=14, color=COLORS["com"],
                                  mec="black", zorder=10)
            # The heading: Lx's horizontal direction from the body centre.
            self.heading = FancyArrow(0.0, 0.0, HEADING_ARROW, 0.0, width=0.012,
                                      head_width=0.07, head_length=0.08,
                                      length_includes_head=True, color=COLORS["heading"],
                                      zorder=10)
            ax.add_patch(self.heading)
        if leg_labels:
            self.labels = [ax.text(0, 0, str(k + 1), fontsize=9, ha="center", va="center",
                                   zorder=11, color="black",
                                   bbox=dict(boxstyle="circle,pad=0.15", fc="white",
                                             ec="0.4", lw=0.6))
                           for k in range(6)]

    def _xy(self, pts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return pts[:, self.ij[0]], pts[:, self.ij[1]]

    def update(self, frame: RobotFrame) -> list:
        body = np.vstack([frame.body_top, frame.body_bottom])[:, self.ij]
        hull = support_hull(body)
        self.fill.set_xy(hull if len(hull) >= 3 else np.zeros((3, 2)))
        self.edges.set_data(*self._xy(body_edges(frame)))
        for key, a, b, _, _ in LEG_PARTS:
            self.parts[key].set_data(*self._xy(_segments(getattr(frame.legs, a),
                                                         getattr(frame.legs, b))))
        self.feet.set_data(*self._xy(frame.legs.foot))
        self.crosses.set_data(*self._xy(frame.supported_feet))
        if self.support is not None:
            hull = support_hull(frame.supported_feet[:, :2])
            self.support.set_xy(hull if len(hull) >= 3 else np.zeros((3, 2)))
            self.com.set_data([frame.com[0]], [frame.com[1]])
            self.heading.set_data(x=frame.body_pos[0], y=frame.body_pos[1],
                                  dx=HEADING_ARROW * math.cos(frame.heading),
                                  dy=HEADING_ARROW * math.sin(frame.heading))
        if self.labels:
            # Put each number just outside its foot, away from the body centre.
            c = frame.body_pos[self.ij]
            for k, txt in enumerate(self.labels):
                p = frame.legs.foot[k, self.ij]
                d = p - c
                txt.set_position(p + 0.17 * d / max(np.linalg.norm(d), 1e-9))
        return self.artists()

    def artists(self) -> list:
        out = [self.fill, self.edges, *self.parts.values(), self.feet, self.crosses]
        if self.support is not None:
            out += [self.support, self.com, self.heading]
        return out + self.labels

    def margin_text(self, frame: RobotFrame) -> str:
        m = support_margin(frame.com[:2], frame.supported_feet[:, :2])
        return (f"stability margin {100 * m:+.1f} cm" if np.isfinite(m)
                else "no support polygon (fewer than 3 supported feet)")


class Robot3D:
    """The robot in a 3-D axes (lines for the legs, a translucent body)."""

    def __init__(self, ax):
        self.ax = ax
        self.body = Poly3DCollection([np.zeros((3, 3))], facecolor=COLORS["body_fill"],
                                     edgecolor="none", alpha=0.55, zorder=4)
        ax.add_collection3d(self.body)
        (self.edges,) = ax.plot([], [], [], color=COLORS["body"], lw=1.0, zorder=5)
        self.parts = {key: ax.plot([], [], [], color=COLORS[key], lw=lw, zorder=6)[0]
                      for key, _, _, _, lw in LEG_PARTS}
        (self.feet,) = ax.plot([], [], [], ls="none", marker="o", ms=3, zorder=8,
                               color=COLORS["foot"])
        (self.crosses,) = ax.plot([], [], [], ls="none", marker="x", ms=7, mew=2,
                                  color=COLORS["cross"], zorder=9)
        (self.com,) = ax.plot([], [], [], ls="none", marker="*", ms=11, mec="black",
                              color=COLORS["com"], zorder=10)

    def update(self, frame: RobotFrame) -> list:
        top, bot = frame.body_top, frame.body_bottom
        faces = [top, bot] + [np.array([top[k], top[(k + 1) % 6], bot[(k + 1) % 6], bot[k]])
                              for k in range(6)]
        self.body.set_verts(faces)
        self.edges.set_data_3d(*body_edges(frame).T)
        for key, a, b, _, _ in LEG_PARTS:
            self.parts[key].set_data_3d(
                *_segments(getattr(frame.legs, a), getattr(frame.legs, b)).T)
        self.feet.set_data_3d(*frame.legs.foot.T)
        self.crosses.set_data_3d(*frame.supported_feet.T)
        self.com.set_data_3d([frame.com[0]], [frame.com[1]], [frame.com[2]])
        return self.artists()

    def artists(self) -> list:
        return [self.body, self.edges, *self.parts.values(), self.feet, self.crosses,
                self.com]


# --- terrain ---------------------------------------------------------------------------

def _block_range(lo: float, hi: float) -> range:
    return range(math.floor(lo / BLOCK), math.floor(hi / BLOCK) + 1)


def _height_cm(terrain: Terrain, i: int, j: int) -> float:
    return 100.0 * terrain.block_bounds(i, j)[4]


def draw_terrain_silhouette(ax, terrain: Terrain, plane: str, extent: tuple[float, float],
                            band: tuple[float, float], norm: Normalize) -> PatchCollection:
    """Block silhouettes seen in a side ("side": X-Z) or front ("front": Y-Z) view.

    Every block of the band ``band`` (across the view direction: y for the side view, x for
    the front view) within ``extent`` (along the horizontal axis) is drawn to scale as a
    rectangle coloured by its height, tallest first, so each layer's colour shows the
    tallest block reaching it. The floor Z = 0 is a thin line.
    """
    rects, colours = [], []
    blocks = []
    for a in _block_range(*extent):
        for c in _block_range(*band):
            i, j = (a, c) if plane == "side" else (c, a)
            h = _height_cm(terrain, i, j)
            if h > 0:
                blocks.append((h, a))
    for h, a in sorted(blocks, reverse=True):
        rects.append(Rectangle((a * BLOCK, 0.0), BLOCK, h / 100.0))
        colours.append(TERRAIN_CMAP(norm(h)))
    coll = PatchCollection(rects, facecolors=colours, edgecolors="#6b4a1f", linewidths=0.5,
                           zorder=2)
    ax.add_collection(coll)
    ax.axhline(0.0, color="#6b4a1f", lw=0.8, zorder=1)
    return coll


def draw_foot_floors(ax, terrain: Terrain, feet: np.ndarray, plane: str) -> None:
    """Under each foot, the top of the block it is over, as a dark line across that block.

    A silhouette shows the tallest block across the view; these lines show which top each
    foot actually stands on (or swings above), so a foot on a low block in front of a tall
    one does not look sunk into it.
    """
    k = 0 if plane == "side" else 1
    for foot in np.atleast_2d(feet):
        z = float(terrain.floor(foot[:2]))
        a0 = np.floor(foot[k] / BLOCK) * BLOCK
        ax.plot([a0, a0 + BLOCK], [z, z], color=COLORS["floor_mark"], lw=2.2,
                solid_capstyle="butt", zorder=3)


def draw_height_map(ax, terrain: Terrain, norm: Normalize, window=None):
    """Top view of the block grid coloured by height [cm] (only the blocks meeting
    ``window``, ((x0, x1), (y0, y1)) [m], where given); returns the mappable."""
    rows, cols = terrain.heights_cm.shape
    i0, i1, j0, j1 = 0, rows, 0, cols
    if window is not None:
        (x0, x1), (y0, y1) = window
        i0, i1 = (int(np.clip(v, 0, rows)) for v in (np.floor(x0 / BLOCK),
                                                       np.floor(x1 / BLOCK) + 1))
        j0, j1 = (int(np.clip(v, 0, cols)) for v in (np.floor(y0 / BLOCK),
                                                       np.floor(y1 / BLOCK) + 1))
        if i1 <= i0 or j1 <= j0:  # nothing of the grid in the window: one block for the
            i0, i1, j0, j1 = 0, 1, 0, 1  # colour scale, out of sight
    xe = np.arange(i0, i1 + 1) * BLOCK
    ye = np.arange(j0, j1 + 1) * BLOCK
    # Outside the grid the floor is Z = 0; a survey has no ground there (grey).
    ax.set_facecolor(TERRAIN_CMAP(norm(0.0)) if terrain.outside_is_ground else NO_GROUND)
    mesh = ax.pcolormesh(xe, ye, terrain.heights_cm[i0:i1, j0:j1].T.astype(float),
                         cmap=TERRAIN_CMAP, norm=norm, edgecolors=(0.42, 0.29, 0.12, 0.35),
                         linewidth=0.4, zorder=0)
    draw_no_foothold(ax, terrain, (i0, i1, j0, j1))
    return mesh


NO_FOOTHOLD = "#7a1f5c"  # blocks without a foothold: tinted and hatched in this colour
NO_GROUND = "#c8c8c8"  # outside a survey


def draw_no_foothold(ax, terrain: Terrain, blocks: tuple[int, int, int, int]) -> None:
    """Tint and hatch the no-foothold blocks among rows i0..i1-1, columns j0..j1-1
    (``blocks`` = (i0, i1, j0, j1)) of a top view; nothing on a terrain without them."""
    if terrain.no_foothold is None:
        return
    i0, i1, j0, j1 = blocks
    ii, jj = np.nonzero(terrain.no_foothold[i0:i1, j0:j1])
    if not ii.size:
        return
    rects = [Rectangle(((i + i0) * BLOCK, (j + j0) * BLOCK), BLOCK, BLOCK)
             for i, j in zip(ii, jj, strict=True)]
    ax.add_collection(PatchCollection(rects, facecolor=(0.48, 0.12, 0.36, 0.35),
                                      edgecolor=NO_FOOTHOLD, hatch="xx", linewidth=0.0,
                                      zorder=0.5))


def terrain_3d(ax, terrain: Terrain, xlim: tuple[float, float], ylim: tuple[float, float],
               norm: Normalize) -> Poly3DCollection:
    """Blocks inside the window as boxes: tops coloured by height, shaded visible sides."""
    polys, colours = [], []
    rows, cols = terrain.heights_cm.shape

    def add(poly, h, shade):
        polys.append(np.array(poly))
        r, g, b, _ = TERRAIN_CMAP(norm(h))
        colours.append((r * shade, g * shade, b * shade, 1.0))

    for i in _block_range(*xlim):
        x0, x1 = max(i * BLOCK, xlim[0]), min((i + 1) * BLOCK, xlim[1])
        if x1 <= x0:
            continue
        for j in _block_range(*ylim):
            y0, y1 = max(j * BLOCK, ylim[0]), min((j + 1) * BLOCK, ylim[1])
            if y1 <= y0:
                continue
            hc = _height_cm(terrain, i, j)
            h = hc / 100.0
            add([(x0, y0, h), (x1, y0, h), (x1, y1, h), (x0, y1, h)], hc, 1.0)
            if not terrain.holds_foot(i, j) and 0 <= i < rows and 0 <= j < cols:
                colours[-1] = to_rgba(NO_FOOTHOLD)  # no foothold: the top tinted
            # Side faces where the neighbour is lower (the only visible ones).
            for di, dj, face, shade in (
                    (-1, 0, [(x0, y0), (x0, y1)], 0.72), (1, 0, [(x1, y0), (x1, y1)], 0.72),
                    (0, -1, [(x0, y0), (x1, y0)], 0.58), (0, 1, [(x0, y1), (x1, y1)], 0.58)):
                hn = _height_cm(terrain, i + di, j + dj) / 100.0
                if hn < h:
                    (ax_, ay_), (bx_, by_) = face
                    add([(ax_, ay_, hn), (bx_, by_, hn), (bx_, by_, h), (ax_, ay_, h)],
                        hc, shade)
    coll = Poly3DCollection(polys, facecolors=colours, edgecolors=(0.42, 0.29, 0.12, 0.3),
                            linewidths=0.3, zorder=1)
    ax.add_collection3d(coll)
    return coll


def set_equal_3d(ax, xlim, ylim, zlim, zoom: float = 1.0) -> None:
    """Limits and a box aspect that make one metre the same length on the three axes."""
    ax.set_xlim(*xlim)
    ax.set_ylim(*ylim)
    ax.set_zlim(*zlim)
    ax.set_box_aspect((xlim[1] - xlim[0], ylim[1] - ylim[0], zlim[1] - zlim[0]), zoom=zoom)
