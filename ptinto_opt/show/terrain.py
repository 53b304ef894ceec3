"""The blocks around a run as meshcat objects: one mesh per height (tops and the sides
facing lower ground, coloured by height as in the 2-D views), the block outlines, and the
floor Z = 0 under the window.
"""

from __future__ import annotations

import math

import meshcat
import meshcat.geometry as mg
import meshcat.transformations as tf
import numpy as np
from matplotlib.colors import to_hex

from ptinto_opt.show.record import ROOT
from ptinto_opt.terrain.ground import BLOCK, Terrain
from ptinto_opt.viz.draw import NO_FOOTHOLD, TERRAIN_CMAP, height_norm

EDGE_COLOUR = 0x6B4A1F
NO_FOOTHOLD_KEY = "no_foothold"  # block_quads' key of the tinted tops without a foothold


def colour(c) -> int:
    """A matplotlib colour (name, hex or RGB(A) tuple) as meshcat's 0xRRGGBB integer."""
    return int(to_hex(c)[1:], 16)


def _quad(a, b, c, d) -> list[np.ndarray]:
    return [np.array(p, dtype=float) for p in (a, b, c, d)]


def block_quads(terrain: Terrain, lo: np.ndarray, hi: np.ndarray
                ) -> dict[int | str, list[list[np.ndarray]]]:
    """{height [cm]: quads} of the visible faces of every block meeting the horizontal
    window [lo, hi] [m]: its top and each side whose neighbour is lower; under
    :data:`NO_FOOTHOLD_KEY`, the tops of the blocks without a foothold, raised 3 mm."""
    quads: dict[int, list] = {}
    rows, cols = terrain.heights_cm.shape
    # Only the grid's blocks can be above the floor Z = 0: the work is bounded by the grid,
    # however far the window reaches.
    for i in range(max(math.floor(lo[0] / BLOCK), 0), min(math.floor(hi[0] / BLOCK) + 1, rows)):
        for j in range(max(math.floor(lo[1] / BLOCK), 0),
                       min(math.floor(hi[1] / BLOCK) + 1, cols)):
            x0, x1, y0, y1, h = terrain.block_bounds(i, j)
            if h <= 0 and terrain.holds_foot(i, j):
                continue
            faces = quads.setdefault(round(h * 100), [])
            top = _quad((x0, y0, h), (x1, y0, h), (x1, y1, h), (x0, y1, h))
            faces.append(top)
            if not terrain.holds_foot(i, j):  # raised a little so it shows above the top
                quads.setdefault(NO_FOOTHOLD_KEY, []).append(
                    [p + np.array([0.0, 0.0, 0.003]) for p in top])
            for di, dj, (p, q) in (
                    (-1, 0, ((x0, y1), (x0, y0))), (1, 0, ((x1, y0), (x1, y1))),
                    (0, -1, ((x0, y0), (x1, y0))), (0, 1, ((x1, y1), (x0, y1)))):
                hn = terrain.block_bounds(i + di, j + dj)[4]
                if hn < h:  # outward, counter-clockwise seen from outside
                    faces.append(_quad((*p, hn), (*q, hn), (*q, h), (*p, h)))
    return quads


def add_terrain(vis: meshcat.Visualizer, terrain: Terrain, lo: np.ndarray,
                hi: np.ndarray) -> None:
    """Record the blocks meeting the window [lo, hi] (x, y [m]) and the floor under it."""
    norm = height_norm(terrain)
    quads = block_quads(terrain, lo, hi)
    edges = []
    heights = sorted(k for k in quads if not isinstance(k, str))  # tinted tops apart
    for h_cm, faces in ((k, quads[k]) for k in heights):
        verts = np.array([p for quad in faces for p in quad])  # 4 own corners per face
        base = 4 * np.arange(len(faces))[:, None]
        tris = np.concatenate([base + [0, 1, 2], base + [0, 2, 3]])
        vis[f"{ROOT}/terrain/blocks_{h_cm}cm"].set_object(
            mg.TriangularMeshGeometry(verts, tris),
            mg.MeshLambertMaterial(color=colour(TERRAIN_CMAP(norm(h_cm)))))
        tops = [quad for quad in faces if np.all([p[2] == quad[0][2] for p in quad])]
        edges += [p for quad in tops for k in range(4) for p in (quad[k], quad[(k + 1) % 4])]
    if tinted := quads.get(NO_FOOTHOLD_KEY):
        verts = np.array([p for quad in tinted for p in quad])
        base = 4 * np.arange(len(tinted))[:, None]
        vis[f"{ROOT}/terrain/no_foothold"].set_object(
            mg.TriangularMeshGeometry(verts, np.concatenate([base + [0, 1, 2],
                                                             base + [0, 2, 3]])),
            mg.MeshLambertMaterial(color=colour(NO_FOOTHOLD)))
    if edges:
        vis[f"{ROOT}/terrain/edges"].set_object(mg.LineSegments(
            mg.PointsGeometry(np.array(edges, dtype=np.float32).T),
            mg.LineBasicMaterial(color=EDGE_COLOUR)))
    size = np.asarray(hi[:2], dtype=float) - lo[:2]
    centre = 0.5 * (np.asarray(hi[:2], dtype=float) + lo[:2])
    floor = vis[f"{ROOT}/terrain/floor"]
    floor.set_object(mg.Box([size[0], size[1], 0.02]),
                     mg.MeshLambertMaterial(color=colour(TERRAIN_CMAP(norm(0.0)))))
    floor.set_transform(tf.translation_matrix([centre[0], centre[1], -0.0105]))
