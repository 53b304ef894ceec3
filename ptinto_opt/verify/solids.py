"""Invariant 8's geometry (PTINTO.md section 5): how deep femurs, tibias and the body prism
reach into the blocks.

A point is inside a block when it lies more than ``tol`` below the block's top and more than
``tol`` inside its four side faces (each block on its own, outside the grid and at height 0
the floor Z = 0 alike). The depths are exact, not sampled: a straight segment's lowest
point over a block's (shrunk) square is at one end of the piece of it over that square, so
each segment is cut where its x-y projection crosses the squares' sides (a 2-D grid walk)
and the pieces' ends are compared with their block's top. The prism's lowest point over a
square is at a vertex of their intersection: on one of its 18 edges (walked like a leg) or
where a vertical corner line of the square enters the prism (clipped against its 8 faces).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ptinto_opt.robot.frames import to_local, to_world
from ptinto_opt.robot.geometry import PTINTO, LegPoints, RobotGeometry
from ptinto_opt.terrain.ground import BLOCK, Terrain

BLOCK_TOL = 1e-3  # [m] invariant 8 (1 mm)
FOOT_END = 0.02  # [m] the tibia's last 2 cm at F: F is governed by invariant 4
SEGMENTS = ("femur", "tibia")


@dataclass(frozen=True)
class Intrusion:
    """How deep each part reaches below the top of a block it is inside (over the block's
    square shrunk by the tolerance) [m], -inf where over none; and that deepest block.

    Attributes:
        legs: (N, 6, 2) femur V1-K and tibia K-F (without its end at F).
        leg_block: (N, 6, 2, 2) the block (i, j) of each leg depth.
        body: (N,) the body prism.
        body_block: (N, 2) the block of each body depth.
    """

    legs: np.ndarray
    leg_block: np.ndarray
    body: np.ndarray
    body_block: np.ndarray


def _cell(coord: np.ndarray) -> np.ndarray:
    """The block index along one axis. Plain flooring (not :func:`block_index`'s rounding):
    the two differ only within float noise of a block's side, where nothing is inside."""
    return np.floor(coord / BLOCK).astype(int)


def _top(terrain: Terrain, i: np.ndarray, j: np.ndarray) -> np.ndarray:
    """The top of block (i, j) [m]; 0 outside the grid (the padded heights' ring)."""
    pad = terrain.heights_padded
    rows, cols = pad.shape
    # Flat indices and min/max, not np.clip: at a check's sizes the wrappers cost most.
    return pad.ravel().take(np.minimum(np.maximum(i + 1, 0), rows - 1) * cols
                            + np.minimum(np.maximum(j + 1, 0), cols - 1))


def _unit(t: np.ndarray) -> np.ndarray:
    """``t`` clipped to [0, 1] (ufuncs: np.clip's wrapper costs more at these sizes)."""
    return np.minimum(np.maximum(t, 0.0), 1.0)


def _bbox_top(terrain: Terrain, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """An upper bound of the block tops under each x-y box (lo, hi) (M, 2+) [m]: the four
    corner blocks' tops where the box spans at most two blocks each way, else the highest
    top of the terrain."""
    i0, i1, j0, j1 = _cell(lo[:, 0]), _cell(hi[:, 0]), _cell(lo[:, 1]), _cell(hi[:, 1])
    top = np.maximum(np.maximum(_top(terrain, i0, j0), _top(terrain, i0, j1)),
                     np.maximum(_top(terrain, i1, j0), _top(terrain, i1, j1)))
    top[(i1 - i0 > 1) | (j1 - j0 > 1)] = max(float(terrain.heights.max(initial=0.0)), 0.0)
    return top


def _side_lines(lo: np.ndarray, hi: np.ndarray, tol: float) -> np.ndarray:
    """The block sides (grid lines +- ``tol``) along one axis from below ``lo`` to above
    ``hi`` (M,) [m], (M, 2n)."""
    k0 = np.floor(lo / BLOCK).astype(int)
    n = int((np.floor(hi / BLOCK).astype(int) - k0).max()) + 2
    line = (k0[:, None] + np.arange(n)) * BLOCK
    return np.concatenate([line - tol, line + tol], axis=1)


def segment_depths(a: np.ndarray, b: np.ndarray, terrain: Terrain, tol: float = BLOCK_TOL
                   ) -> tuple[np.ndarray, np.ndarray]:
    """For world segments a-b (M, 3): the depth of the deepest point below the top of a
    block whose square shrunk by ``tol`` holds it (M,) [m] (-inf: none), and that block
    (M, 2)."""
    depth = np.full(len(a), -np.inf)
    block = np.zeros((len(a), 2), dtype=int)
    cand = np.arange(len(a))
    p, q = a, b
    # Twice: keep the segments reaching below the tops under their x-y box (most are
    # clear), and of them the part below those tops (no higher point can be inside).
    for _ in range(2):
        lo, hi = np.minimum(p, q), np.maximum(p, q)
        top = _bbox_top(terrain, lo, hi)
        keep = lo[:, 2] < top - tol
        cand, p, q, top = cand[keep], p[keep], q[keep], top[keep]
        if cand.size == 0:
            return depth, block
        d = q - p
        with np.errstate(divide="ignore", invalid="ignore"):
            t = _unit(np.where(d[:, 2] == 0, 0.0, (top - p[:, 2]) / d[:, 2]))
        up = d[:, 2:] > 0  # z rises from p to q: keep p to the top, else the top to q
        cut = p + t[:, None] * d
        p, q = np.where(up, p, cut), np.where(up, cut, q)
    d = q - p
    lo, hi = np.minimum(p, q), np.maximum(p, q)
    # The segment's parameters t where it crosses a shrunk square's side (x or y = a grid
    # line +- tol), clipped to [0, 1]; between two of them it lies over one square or a gap.
    cuts = [np.zeros((len(p), 1)), np.ones((len(p), 1))]
    for ax in (0, 1):
        lines = _side_lines(lo[:, ax], hi[:, ax], tol)
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (lines - p[:, ax, None]) / d[:, ax, None]
        cuts.append(_unit(np.where(np.isfinite(t), t, 0.0)))
    t = np.sort(np.concatenate(cuts, axis=1), axis=1)
    ta, tb = t[:, :-1], t[:, 1:]
    mid = p[:, None, :] + (0.5 * (ta + tb))[..., None] * d[:, None, :]
    x, y = mid[..., 0], mid[..., 1]
    i, j = _cell(x), _cell(y)
    inside = ((tb > ta) & (x - i * BLOCK > tol) & ((i + 1) * BLOCK - x > tol)
              & (y - j * BLOCK > tol) & ((j + 1) * BLOCK - y > tol))
    z_low = p[:, None, 2] + d[:, None, 2] * np.where(d[:, None, 2] > 0, ta, tb)
    dep = np.where(inside, _top(terrain, i, j) - z_low, -np.inf)
    best = np.argmax(dep, axis=1)
    rows = np.arange(len(p))
    depth[cand] = dep[rows, best]
    block[cand] = np.stack([i[rows, best], j[rows, best]], axis=1)
    return depth, block


@lru_cache(maxsize=8)
def prism_local(geo: RobotGeometry = PTINTO) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The body prism in the local frame: its 12 vertices (bottom hexagon, then top, each
    counter-clockwise), its 18 edges as vertex index pairs, and its 8 faces as half-spaces
    n . r <= c, (8, 4) rows (n, c); computed once per geometry (read-only arrays)."""
    az = np.sort(np.asarray(geo.edge_azimuths))
    ring = geo.edge_radius * np.stack([np.cos(az), np.sin(az)], axis=1)
    h = geo.body_half_height
    verts = np.concatenate([np.c_[ring, np.full(6, -h)], np.c_[ring, np.full(6, h)]])
    k = np.arange(6)
    edges = np.concatenate([np.c_[k, (k + 1) % 6], np.c_[k + 6, (k + 1) % 6 + 6],
                            np.c_[k, k + 6]])
    side = np.roll(ring, -1, axis=0) - ring
    normal = np.c_[side[:, 1], -side[:, 0]] / np.hypot(side[:, 0], side[:, 1])[:, None]
    faces = np.concatenate([np.c_[normal, np.zeros(6), (normal * ring).sum(axis=1)],
                            [[0.0, 0.0, -1.0, h], [0.0, 0.0, 1.0, h]]])
    for a in (verts, edges, faces):
        a.flags.writeable = False
    return verts, edges, faces


def _corner_depths(body_pos: np.ndarray, body_rot: np.ndarray, lo: np.ndarray,
                   hi: np.ndarray, terrain: Terrain, geo: RobotGeometry, tol: float
                   ) -> tuple[np.ndarray, np.ndarray]:
    """Where the vertical corner lines of the shrunk squares under each body's x-y box
    (lo, hi) (M, 2) enter the prism: the deepest depth below their block's top (M,) and
    that block (M, 2)."""
    axes = []
    for ax in (0, 1):
        axes.append(_side_lines(lo[:, ax], hi[:, ax], tol))  # (M, 2n)
    cx = np.repeat(axes[0][:, :, None], axes[1].shape[1], axis=2).reshape(len(lo), -1)
    cy = np.repeat(axes[1][:, None, :], axes[0].shape[1], axis=1).reshape(len(lo), -1)
    # The line (cx, cy, 0) + s e_z in the local frame: r0 + s v, v = B^T e_z; Cyrus-Beck.
    r0 = to_local(body_pos, body_rot, np.stack([cx, cy, np.zeros_like(cx)], axis=-1))
    v = body_rot[:, 2, :]  # (M, 3)
    faces = prism_local(geo)[2]
    num = faces[:, 3] - r0 @ faces[:, :3].T  # (M, K, 8): c - n . r0
    den = (v @ faces[:, :3].T)[:, None, :]  # (M, 1, 8): n . v
    with np.errstate(divide="ignore", invalid="ignore"):
        s = num / den
    enter = np.where(den < 0, s, -np.inf).max(axis=2)
    leave = np.where(den > 0, s, np.inf).min(axis=2)
    parallel_out = ((den == 0) & (num < 0)).any(axis=2)
    hit = (enter <= leave) & ~parallel_out
    i, j = _cell(cx), _cell(cy)
    dep = np.where(hit, _top(terrain, i, j) - enter, -np.inf)
    best = np.argmax(dep, axis=1)
    rows = np.arange(len(lo))
    return dep[rows, best], np.stack([i[rows, best], j[rows, best]], axis=1)


def leg_points_world(body_pos: np.ndarray, body_rot: np.ndarray, pts: LegPoints
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """V1, K and F of every leg in the world, (N, 6, 3) each (body pose (N, 3), (N, 3, 3))."""
    v1, knee, foot = to_world(body_pos, body_rot, np.stack([pts.v1, pts.knee, pts.foot],
                                                           axis=1)).transpose(1, 0, 2, 3)
    return v1, knee, foot


def intrusions(body_pos: np.ndarray, body_rot: np.ndarray,
               legs_world: tuple[np.ndarray, np.ndarray, np.ndarray], terrain: Terrain,
               geo: RobotGeometry = PTINTO, tol: float = BLOCK_TOL) -> Intrusion:
    """Invariant 8's depths of every row (body pose (N, 3), (N, 3, 3); V1, K, F in the
    world, as :func:`leg_points_world` gives them)."""
    n = len(body_pos)
    v1, knee, foot = legs_world
    end = foot + FOOT_END / geo.tibia * (knee - foot)
    a = np.stack([v1, knee], axis=2).reshape(-1, 3)  # (row, leg, segment) flattened
    b = np.stack([knee, end], axis=2).reshape(-1, 3)
    legs, leg_block = segment_depths(a, b, terrain, tol)
    body = np.full(n, -np.inf)
    body_block = np.zeros((n, 2), dtype=int)
    verts, edges, _ = prism_local(geo)
    world = to_world(body_pos, body_rot, np.broadcast_to(verts, (n, 12, 3)))
    lo, hi = world.min(axis=1), world.max(axis=1)
    rows = np.flatnonzero(lo[:, 2] < _bbox_top(terrain, lo, hi) - tol)
    if rows.size:
        w = world[rows]
        dep, blk = segment_depths(w[:, edges[:, 0]].reshape(-1, 3),
                                  w[:, edges[:, 1]].reshape(-1, 3), terrain, tol)
        dep, blk = dep.reshape(len(rows), 18), blk.reshape(len(rows), 18, 2)
        best = np.argmax(dep, axis=1)
        r = np.arange(len(rows))
        c_dep, c_blk = _corner_depths(body_pos[rows], body_rot[rows], lo[rows], hi[rows],
                                      terrain, geo, tol)
        corner = c_dep > dep[r, best]
        body[rows] = np.where(corner, c_dep, dep[r, best])
        body_block[rows] = np.where(corner[:, None], c_blk, blk[r, best])
    return Intrusion(legs.reshape(n, 6, 2), leg_block.reshape(n, 6, 2, 2), body, body_block)
