"""Surveyed surfaces the survey tests write: a river bank in UTM 33N at 5 cm pixels, as a
GeoTIFF (boulders, a pond of no data) and as the same surface's LAZ cloud."""

from __future__ import annotations

import numpy as np

WEST, NORTH = 400010.13, 5000030.27  # [m] the raster's north-west corner (UTM 33N)
PIXEL = 0.05  # [m]
SIZE = (16.0, 10.0)  # [m] east, north
NODATA = -9999.0
POND = (11.0, 8.3, 0.9)  # local-to-corner (x, y, radius) [m] of the pond
BOULDERS = ((8.0, 8.6, 0.3, 0.45), (4.0, 1.0, 0.25, 0.35), (13.5, 1.2, 0.3, 0.5))


def river_bank_surface() -> np.ndarray:
    """Heights [m] (rows southward, cols eastward), NaN in the pond."""
    nx, ny = round(SIZE[0] / PIXEL), round(SIZE[1] / PIXEL)
    x = (np.arange(nx) + 0.5) * PIXEL
    y = SIZE[1] - (np.arange(ny) + 0.5) * PIXEL  # from the south edge, rows southward
    xx, yy = np.meshgrid(x, y)
    z = 101.0 - 0.02 * np.clip(xx - 6.0, 0.0, None)  # a level bank, then 2 cm/m down
    for bx, by, r, h in BOULDERS:
        d2 = ((xx - bx) ** 2 + (yy - by) ** 2) / r ** 2
        z = np.where(d2 < 1.0, z + h * np.sqrt(np.clip(1.0 - d2, 0.0, 1.0)), z)
    px, py, pr = POND
    z[(xx - px) ** 2 + (yy - py) ** 2 < pr ** 2] = np.nan
    return z


def north_up(west: float, north: float, dx: float, dy: float):
    """The affine transform of a north-up raster whose north-west corner is (west, north)
    [m] with pixels dx east by dy south [m]."""
    from affine import Affine

    return Affine(dx, 0.0, west, 0.0, -dy, north)


def write_river_bank_tif(path, z: np.ndarray | None = None, crs: str = "EPSG:32633",
                         units: str | None = None) -> None:
    import rasterio

    z = river_bank_surface() if z is None else z
    with rasterio.open(path, "w", driver="GTiff", height=z.shape[0], width=z.shape[1],
                       count=1, dtype="float32", crs=crs, nodata=NODATA,
                       transform=north_up(WEST, NORTH, PIXEL, PIXEL)) as ds:
        ds.write(np.where(np.isnan(z), NODATA, z).astype(np.float32), 1)
        if units:
            ds.units = (units,)


def river_bank_points(z: np.ndarray | None = None) -> np.ndarray:
    """The surface's valid pixel centres as (n, 3) map points [m]."""
    z = river_bank_surface() if z is None else z
    rows, cols = np.nonzero(np.isfinite(z))
    e = WEST + (cols + 0.5) * PIXEL
    n = NORTH - (rows + 0.5) * PIXEL
    return np.c_[e, n, z[rows, cols]]


def write_las(path, pts: np.ndarray, crs_epsg: int | None = 32633) -> None:
    import laspy
    import pyproj

    header = laspy.LasHeader(point_format=3, version="1.4")
    header.scales = np.array([0.001, 0.001, 0.001])
    header.offsets = np.floor(pts.min(axis=0)) if len(pts) else np.zeros(3)
    if crs_epsg is not None:
        header.add_crs(pyproj.CRS.from_epsg(crs_epsg))
    las = laspy.LasData(header)
    las.x, las.y, las.z = pts[:, 0], pts[:, 1], pts[:, 2]
    las.write(str(path))
