"""Narrow passages: ways between tall blocks narrower than the robot can ever be
(docs/passability.md, "Narrow passages"; PTINTO.md section 11).

The proof, for ground whose blocks are either low (at most g_max, the ground a foot may
stand on) or tall:

1. Tall blocks rise more than :func:`~ptinto_opt.terrain.passability.climb_bound` above
   g_max, so no foot ever stands on one (as in :mod:`ptinto_opt.terrain.enclosure`), and
   more than ``r + rho`` above it (r: a foot's reach, rho: :func:`knee_radius`), so no
   knee ever rises above one: a knee over a tall block would lie inside it (invariant 8).
2. Three or more feet stand within the ground's spread s of each other (invariants 4,
   5), and where the body's corners are over the grid they lie above its blocks
   (invariant 8), so no more than s below a supported foot. That bounds the body's tilt
   (:func:`max_tilt`), and over that tilt the six knees' horizontal extent along any
   direction is at least ``w`` (:func:`smallest_width`). Where the body may be beside
   the grid, ``w`` is taken over every orientation.
3. The knees lie within rho of the body centre c. Where the open ground (the plane less
   the tall blocks) within rho of c lies in a strip along x or along y narrower than w,
   no state has its body centre at c: c is *pinched*.
4. The body centre moves at most 1 cm between states, so a start and a goal separated by
   pinched cells of the 10 cm grid (8-connected open cells) are never joined.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ptinto_opt.robot.footprint import body_corners, knee_radius, smallest_width
from ptinto_opt.robot.geometry import PTINTO, RobotGeometry
from ptinto_opt.terrain.ground import BLOCK, Terrain
from ptinto_opt.terrain.passability import (
    SLACK,
    climb_bound,
    foot_radius,
    leg_height_range,
    support_sets,
)

CELL = 0.1  # [m] the grid of body centres tested (a divisor of BLOCK)
TILT_STEP = math.radians(1.0)  # [rad] the sampling of world-up directions
BLOCK_TOL = 1e-3  # [m] invariant 8's tolerance: a knee may lie this far inside a block


@lru_cache(maxsize=16)
def max_tilt(spread: float = 0.0, geo: RobotGeometry = PTINTO) -> float:
    """A guaranteed upper bound [rad] of the body's tilt (Lz from Z) while three or more
    feet (a support of :func:`support_sets`) stand within ``spread`` [m] of each other
    and no body corner lies more than ``spread`` below them.

    For world-up n in the body frame, leg j's foot height lies in [lo_j(n), hi_j(n)]
    (:func:`leg_height_range`); a support J needs max_J lo - min_J hi <= spread and
    max_J lo - min_corners n . b <= spread. That function is 2r-Lipschitz in n (r:
    :func:`foot_radius`); n is sampled every
    ``TILT_STEP`` in tilt and azimuth, each cell within a chord of TILT_STEP / sqrt(2)
    of its sample, and the bound is the largest tilt of a cell that may hold a support.
    """
    sets = support_sets()
    member = np.array([[j in s for j in range(6)] for _, s in sets])
    slack = 2 * foot_radius(geo) * TILT_STEP / math.sqrt(2)
    tilts = np.arange(0.0, math.pi + TILT_STEP / 2, TILT_STEP)
    phi = np.arange(0.0, 2 * math.pi, TILT_STEP)
    best = 0.0
    for chunk in np.array_split(tilts, 12):
        tt, pp = np.meshgrid(chunk, phi, indexing="ij")
        n = np.stack([np.sin(tt) * np.cos(pp), np.sin(tt) * np.sin(pp), np.cos(tt)], -1)
        lo, hi = leg_height_range(n.reshape(-1, 3), geo)
        low = np.where(member[None], lo[:, None, :], -np.inf).max(axis=-1)
        high = np.where(member[None], hi[:, None, :], np.inf).min(axis=-1)
        floor = (n.reshape(-1, 3) @ body_corners(geo).T).min(axis=1)
        need = np.maximum(low - high, low - floor[:, None])
        ok = (need.min(axis=1) <= spread + 2 * SLACK + slack).reshape(tt.shape)
        if ok.any():
            best = max(best, float(tt[ok].max()))
    return min(math.pi, best + TILT_STEP / 2)


@dataclass(frozen=True)
class NarrowPassage:
    """A proof that the passages between tall blocks are too narrow. Lengths in m.

    width: the narrowest open strip across the pinched cells between the start's side
    and the goal's (grown by invariant 8's tolerance on each side); least: the robot's
    smallest horizontal extent (the bound); tilt: the
    tilt bound it holds for [rad]; tall: the lowest tall block [m]; g_max: the highest
    other ground; rows, columns: the extent of the tall blocks closing the passage;
    reason: one line for the user.
    """

    width: float
    least: float
    tilt: float
    tall: float
    g_max: float
    rows: tuple[int, int]
    columns: tuple[int, int]
    reason: str


def _tall_split(terrain: Terrain, rise: float, geo: RobotGeometry
                ) -> tuple[float, float, float] | None:
    """(tall, g_min, g_max): the lowest height counted tall, and the other ground's
    range [m], for the largest set of tall blocks the proof allows; None without."""
    h = terrain.heights
    for t in np.unique(h):  # ascending: the first that works holds the most blocks
        low = h[h < t]
        g_min = min(0.0, float(low.min()) if low.size else 0.0)
        g_max = max(0.0, float(low.max()) if low.size else 0.0)
        if (t > 0.0 and t - g_max > rise + SLACK
                and t - g_max > climb_bound(g_max - g_min) + SLACK):
            return float(t), g_min, g_max
    return None


def narrow_passage(terrain: Terrain, start_xy, goal, tilt_premise: float | None = None,
                   geo: RobotGeometry = PTINTO) -> NarrowPassage | None:
    """The narrow-passage proof for a run from ``start_xy`` [m] to ``goal`` (a
    :class:`~ptinto_opt.navigation.goals.Goal`), or None when it does not hold.

    Args:
        tilt_premise: a bound of the body's tilt [rad] the proof may rest on besides the
            invariants (a planner's own bound); None: the invariants' (:func:`max_tilt`).
    """
    from scipy.ndimage import label, maximum_filter, minimum_filter

    rho = knee_radius(geo)
    split = _tall_split(terrain, foot_radius(geo) + rho, geo)
    if split is None:
        return None
    tall_h, g_min, g_max = split
    tilt = max_tilt(math.ceil((g_max - g_min) / 1e-3) * 1e-3, geo)
    premised = tilt_premise is not None and tilt_premise < tilt
    tilt = min(tilt, tilt_premise) if premised else tilt
    least = smallest_width(tilt, geo)
    anyway = least if premised else smallest_width(math.pi / 2, geo)  # beside the grid
    rows, cols = terrain.heights_cm.shape
    pad = rho + 2 * CELL + 1.0
    ends = [np.asarray(start_xy, dtype=float)]
    if not goal.is_line:
        ends.append(goal.point)
    x0 = min(0.0, *(e[0] for e in ends)) - pad
    x1 = max(rows * BLOCK, *(e[0] for e in ends)) + pad
    y0 = min(0.0, *(e[1] for e in ends)) - pad
    y1 = max(cols * BLOCK, *(e[1] for e in ends)) + pad
    x0, y0 = math.floor(x0 / BLOCK) * BLOCK, math.floor(y0 / BLOCK) * BLOCK
    nx, ny = math.ceil((x1 - x0) / CELL), math.ceil((y1 - y0) / CELL)
    if nx * ny > 4_000_000:
        return None
    cx = x0 + CELL * (np.arange(nx) + 0.5)
    cy = y0 + CELL * (np.arange(ny) + 0.5)
    tall = terrain.height_at(*np.meshgrid(cx, cy, indexing="ij")) >= tall_h
    # Open cells' extents (grown by the tolerance), inf where tall: per cell centre, the
    # open extent within rho (and a cell's half diagonal) of it.
    r = (rho + CELL / math.sqrt(2)) / CELL
    k = math.ceil(r + 0.5)
    off = np.arange(-k, k + 1)
    disc = np.hypot(*np.meshgrid(off, off, indexing="ij")) <= r + math.sqrt(0.5)
    big = 1e9
    xlo = np.where(tall, big, (cx[:, None] - CELL / 2 - BLOCK_TOL) * np.ones((1, ny)))
    xhi = np.where(tall, -big, (cx[:, None] + CELL / 2 + BLOCK_TOL) * np.ones((1, ny)))
    ylo = np.where(tall, big, (cy[None, :] - CELL / 2 - BLOCK_TOL) * np.ones((nx, 1)))
    yhi = np.where(tall, -big, (cy[None, :] + CELL / 2 + BLOCK_TOL) * np.ones((nx, 1)))
    span_x = (maximum_filter(xhi, footprint=disc, mode="nearest")
              - minimum_filter(xlo, footprint=disc, mode="nearest"))
    span_y = (maximum_filter(yhi, footprint=disc, mode="nearest")
              - minimum_filter(ylo, footprint=disc, mode="nearest"))
    across = np.minimum(span_x, span_y)
    corner = float(np.linalg.norm(body_corners(geo)[0])) + CELL
    over = ((cx[:, None] - corner >= 0) & (cx[:, None] + corner <= rows * BLOCK)
            & (cy[None, :] - corner >= 0) & (cy[None, :] + corner <= cols * BLOCK))
    pinched = (across < np.where(over, least, anyway)) | tall
    labels, _ = label(~pinched, structure=np.ones((3, 3), dtype=int))
    si = min(max(int((ends[0][0] - x0) // CELL), 0), nx - 1)
    sj = min(max(int((ends[0][1] - y0) // CELL), 0), ny - 1)
    mine = labels[si, sj]
    gx, gy = np.meshgrid(cx, cy, indexing="ij")
    if goal.is_line:
        at_goal = gx >= goal.x
    else:
        at_goal = np.hypot(gx - goal.x, gy - goal.y) <= goal.radius + CELL
    if mine and (labels[at_goal] == mine).any():
        return None
    if not mine and not goal.is_line:
        return None  # the start itself pinched: a robot standing there disproves it
    border = np.zeros_like(tall)
    border[[0, -1], :] = border[:, [0, -1]] = True
    closed = labels == mine if mine else np.zeros_like(tall)
    if mine and (closed & border).any():  # the start's side is open: the goal's is closed
        goal_ids = set(np.unique(labels[at_goal])) - {0}
        if goal_ids & set(np.unique(labels[border])):
            return None
        closed = np.isin(labels, list(goal_ids))
        if not closed.any():
            return None
    from scipy.ndimage import binary_dilation

    ring = binary_dilation(closed, structure=np.ones((3, 3), dtype=bool)) & pinched & ~tall
    if not ring.any():
        return None
    lab, _ = label(pinched & ~tall, structure=np.ones((3, 3), dtype=int))
    passage = np.isin(lab, list(set(np.unique(lab[ring])) - {0}))
    width = float(across[passage].min())
    near = binary_dilation(ring, structure=disc) & tall
    bi, bj = np.nonzero(near)
    r_blocks = np.floor((cx[bi] - 1e-9) / BLOCK).astype(int)
    c_blocks = np.floor((cy[bj] - 1e-9) / BLOCK).astype(int)
    rr = (int(r_blocks.min()), int(r_blocks.max()))
    cc = (int(c_blocks.min()), int(c_blocks.max()))
    reason = (f"impassable: the way to the goal passes between blocks {100 * tall_h:g} cm "
              f"high or more (rows {rr[0]}-{rr[1]}, columns {cc[0]}-{cc[1]}) through "
              f"a passage {width:.3f} m wide at its narrowest, narrower than the robot's smallest "
              f"horizontal extent of {least:.3f} m (its body corners' and knees' extent "
              f"over every posture of Table I and every tilt up to "
              f"{math.degrees(tilt):.1f} deg, "
              + ("the planner's own tilt bound" if premised else
                 f"the most three supported feet allow on ground of "
                 f"{100 * (g_max - g_min):g} cm spread")
              + f"); no knee can rise above those "
              f"blocks ({100 * (tall_h - g_max):g} cm above the ground, more than a "
              f"foot's reach and a knee's distance from the body centre, "
              f"{foot_radius(geo) + rho:.3f} m) (docs/passability.md)")
    return NarrowPassage(width, least, tilt, tall_h, g_max, rr, cc, reason)
