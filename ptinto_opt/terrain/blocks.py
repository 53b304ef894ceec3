"""Samples to conservative blocks (PTINTO.md section 9): a block's height is the highest
valid sample in its 50 cm square, minus the datum, rounded up to a whole cm; a block
with too little data or too rough is marked as holding no foothold.

A raster sample covers its pixel: a block takes every pixel that overlaps it, and its
valid fraction is the share of its area covered by pixels holding data (nothing is
interpolated; a pixel larger than a block gives its value to every block it covers). A
cloud's sample is its point.
"""

from __future__ import annotations

import math

import numpy as np

from ptinto_opt.errors import SurveyError
from ptinto_opt.input_limits import MAX_HEIGHT_CM
from ptinto_opt.terrain.grid import BLOCK

MIN_CLOUD_POINTS = 4  # a cloud's block with fewer points holds no foothold
_EPS = 1e-9


def axis_segments(edge0: float, step: float, n: int, origin: float, blocks: int
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The pieces of one axis cut at pixel and block edges: pixels ``n`` from ``edge0``
    [m] at ``step`` [m]; blocks ``blocks`` from ``origin`` [m].

    Returns:
        (pixel index, block index (non-decreasing), length [m]) of every piece inside
        both.
    """
    u = (edge0 + step * np.arange(n + 1) - origin) / BLOCK
    lo, hi = max(u[0], 0.0), min(u[-1], float(blocks))
    if hi <= lo:
        return (np.zeros(0, int),) * 2 + (np.zeros(0),)
    cuts = np.unique(np.concatenate([u[(u > lo) & (u < hi)],
                                     np.arange(math.ceil(lo), math.floor(hi) + 1),
                                     [lo, hi]]))
    cuts = cuts[(cuts >= lo) & (cuts <= hi)]
    a, b = cuts[:-1], cuts[1:]
    keep = b - a > _EPS
    a, b = a[keep], b[keep]
    mid = 0.5 * (a + b)
    pix = np.clip(np.floor((mid * BLOCK + origin - edge0) / step).astype(int), 0, n - 1)
    return pix, np.floor(mid).astype(int), (b - a) * BLOCK


def _reduce(values: np.ndarray, groups: np.ndarray, ufunc, axis: int):
    """``ufunc.reduceat`` over runs of equal ``groups`` (non-decreasing) along ``axis``;
    returns the reduced values and each run's group."""
    starts = np.flatnonzero(np.r_[True, np.diff(groups) != 0])
    return ufunc.reduceat(values, starts, axis=axis), groups[starts]


class Accumulator:
    """Per block: the highest and lowest valid sample [m], the valid area [m^2] (raster)
    or the point count (cloud), over a grid of ``shape`` blocks from ``origin`` (E0, N0)
    [m]."""

    def __init__(self, origin: tuple[float, float], shape: tuple[int, int]):
        self.origin, self.shape = origin, shape
        self.zmax = np.full(shape, -np.inf)
        self.zmin = np.full(shape, np.inf)
        self.area = np.zeros(shape)
        self.count = np.zeros(shape, dtype=np.int64)

    def add_raster(self, z: np.ndarray, west: float, south: float, dx: float, dy: float
                   ) -> None:
        """Pixels ``z`` (rows northward, cols eastward; NaN: no data) whose first pixel's
        south-west corner is (west, south) [m], spacing dx, dy [m]."""
        pe, be, le = axis_segments(west, dx, z.shape[1], self.origin[0], self.shape[0])
        pn, bn, ln = axis_segments(south, dy, z.shape[0], self.origin[1], self.shape[1])
        if not (pe.size and pn.size):
            return
        a = z.T[pe][:, pn]  # (east pieces, north pieces)
        ok = np.isfinite(a)
        hi, ie = _reduce(np.where(ok, a, -np.inf), be, np.maximum, 0)
        hi, jn = _reduce(hi, bn, np.maximum, 1)
        lo, _ = _reduce(np.where(ok, a, np.inf), be, np.minimum, 0)
        lo, _ = _reduce(lo, bn, np.minimum, 1)
        ar, _ = _reduce(ok * le[:, None] * ln[None, :], be, np.add, 0)
        ar, _ = _reduce(ar, bn, np.add, 1)
        ix = np.ix_(ie, jn)
        self.zmax[ix] = np.maximum(self.zmax[ix], hi)
        self.zmin[ix] = np.minimum(self.zmin[ix], lo)
        self.area[ix] += ar

    def add_points(self, e: np.ndarray, n: np.ndarray, z: np.ndarray) -> None:
        """Points at (e, n) [m] with heights z [m]."""
        i = np.floor((e - self.origin[0]) / BLOCK + _EPS).astype(np.int64)
        j = np.floor((n - self.origin[1]) / BLOCK + _EPS).astype(np.int64)
        ok = (i >= 0) & (i < self.shape[0]) & (j >= 0) & (j < self.shape[1]) & np.isfinite(z)
        flat = i[ok] * self.shape[1] + j[ok]
        np.maximum.at(self.zmax.reshape(-1), flat, z[ok])
        np.minimum.at(self.zmin.reshape(-1), flat, z[ok])
        self.count += np.bincount(flat, minlength=self.count.size).reshape(self.shape)

    def blocks(self, cloud: bool, max_roughness: float, min_valid_fraction: float,
               datum: float | None, name: str) -> tuple[np.ndarray, np.ndarray, float]:
        """(heights [cm], no-foothold mask, datum [m]) of the blocks.

        Args:
            cloud: the samples were points (a block needs 4), else pixels (a block needs
                ``min_valid_fraction`` of its area).
            max_roughness: the largest span of a foothold block's samples [m].
            min_valid_fraction: the least share of a block's area with data.
            datum: z0 [m]; None for the lowest block height.
            name: the source, for messages.
        """
        has = np.isfinite(self.zmax)
        if not has.any():
            raise SurveyError(f"{name}: no valid sample lies in the blocks")
        enough = (self.count >= MIN_CLOUD_POINTS if cloud
                  else self.area >= min_valid_fraction * BLOCK * BLOCK - 1e-12)
        rough = np.where(has, self.zmax - self.zmin, 0.0) > max_roughness + _EPS
        no_foothold = ~has | ~enough | rough
        z0 = float(self.zmax[has].min()) if datum is None else float(datum)
        rel = (self.zmax - z0) * 100.0
        if has.any() and rel[has].min() < -_EPS:
            raise SurveyError(f"{name}: the datum {z0:g} m lies above the lowest block "
                              f"({z0 + rel[has].min() / 100:.3f} m)")
        cm = np.zeros(self.shape, dtype=np.int64)
        # Rounded up, the float noise of the subtraction set aside (1e-6 cm).
        cm[has] = np.ceil(np.round(rel[has], 6)).astype(np.int64)
        top = int(cm.max())
        if top > MAX_HEIGHT_CM:
            raise SurveyError(f"{name}: the blocks rise {top} cm above the datum, beyond "
                              f"the limit of {MAX_HEIGHT_CM} cm (give a smaller region)")
        return fill_holes(cm, has), no_foothold, z0


def fill_holes(cm: np.ndarray, has: np.ndarray) -> np.ndarray:
    """Blocks without a sample take the highest height of the blocks around them (8
    neighbours), grown inward from the rim until every block has one."""
    from scipy.ndimage import maximum_filter

    cm, has = cm.copy(), has.copy()
    while not has.all():
        near = maximum_filter(np.where(has, cm, -1), size=3, mode="constant", cval=-1)
        new = ~has & (near >= 0)
        cm[new], has[new] = near[new], True
    return cm
