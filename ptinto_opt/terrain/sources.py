"""Survey sources (PTINTO.md section 9), each opened as samples in a projected map CRS in
metres: rasters read by windows, point clouds by chunks, so memory stays bounded.

- a raster: a GeoTIFF or any file rasterio reads; a geographic CRS (or one in feet) is
  warped to its UTM zone (each new pixel the highest source sample it covers);
- an array: ``.npy``, ``.npz`` or a 16-bit PNG with a JSON sidecar (``SRC.json`` or
  ``SRC`` with ``.json`` for its ending), read as a raster held in memory;
- a point cloud: LAS or LAZ (laspy, chunked), PLY (plyfile), or x,y,z text.

A sidecar may hold ``crs``, ``vertical_unit`` (m, ft, us-ft), and for arrays
``spacing`` [dx, dy] and ``origin`` [west, north] (the first sample's outer corner, in
the CRS's units), ``scale`` and ``offset`` (height = value x scale + offset), ``nodata``
and ``array`` (the key of an ``.npz``).
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Iterator
from contextlib import ExitStack
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ptinto_opt.errors import SurveyError
from ptinto_opt.input_limits import (
    MAX_SURVEY_FILE_BYTES,
    MAX_SURVEY_JSON_BYTES,
    MAX_SURVEY_SAMPLES,
    SURVEY_WINDOW_SAMPLES,
)
from ptinto_opt.jsonio import read_json
from ptinto_opt.terrain.georef import (
    crs_name,
    require,
    utm_of,
    vertical_factor,
)

Chunk = tuple[np.ndarray, np.ndarray, np.ndarray]  # east, north [m], height [m]


@dataclass(frozen=True)
class Grid:
    """A north-up raster in map metres: ``read(r0, r1, c0, c1)`` gives rows r0..r1-1
    (southward) and columns c0..c1-1 (all by default) as heights [m], NaN for no data.

    Attributes:
        west, north: the outer corner of sample (0, 0) [m].
        dx, dy: the sample spacing east and south [m].
        shape: (rows, cols).
    """

    west: float
    north: float
    dx: float
    dy: float
    shape: tuple[int, int]
    read: Callable[[int, int], np.ndarray]


@dataclass(frozen=True)
class Source:
    """An opened survey source: its CRS name, bounds (west, south, east, north) [m], its
    raster (``grid``) or its cloud (``chunks()``: an iterator over point chunks), the
    share of no data among its samples (None for a cloud) and how many samples it has."""

    path: str
    crs: str
    bounds: tuple[float, float, float, float]
    grid: Grid | None
    chunks: Callable[[], Iterator[Chunk]] | None
    samples: int
    nodata_share: float | None


def sidecar(path: Path) -> dict:
    """The JSON sidecar of ``path`` ({} when there is none)."""
    for side in (Path(str(path) + ".json"), path.with_suffix(".json")):
        if side.is_file() and side != path:
            data = read_json(side, "survey sidecar", SurveyError, MAX_SURVEY_JSON_BYTES)
            if not isinstance(data, dict):
                raise SurveyError(f"{side}: a survey sidecar must be a JSON object")
            return data
    return {}


def source_crs(text, path: Path, where: str):
    pyproj = require("pyproj")
    if text is None:
        raise SurveyError(f"{path}: {where} has no CRS and no sidecar gives one "
                          f"({path.name}.json with \"crs\": \"EPSG:n\")")
    try:
        return pyproj.CRS.from_user_input(text)
    except pyproj.exceptions.CRSError as exc:
        raise SurveyError(f"{path}: CRS {str(text)[:40]!r} cannot be read ({exc})") from None


def needs_utm(crs) -> bool:
    """Whether the map must be reprojected: geographic, or not in metres."""
    h = crs.sub_crs_list[0] if crs.is_compound else crs
    return h.is_geographic or any(a.unit_conversion_factor != 1.0 for a in h.axis_info
                                  if a.direction.lower() in ("east", "north"))


def height_factor(crs, declared, path: Path) -> float:
    """Metres per height unit; SurveyError when the heights' unit cannot be told."""
    if declared is None and not (crs.is_compound or len(crs.axis_info) > 2):
        h = crs
        if any(a.unit_conversion_factor != 1.0 for a in h.axis_info
               if a.direction.lower() in ("east", "north")) and not h.is_geographic:
            raise SurveyError(f"{path}: the heights' unit cannot be told: the CRS is in "
                              f"{h.axis_info[0].unit_name} and nothing says the heights are "
                              "(give \"vertical_unit\" in a sidecar)")
    try:
        return vertical_factor(crs, declared)
    except SurveyError as exc:
        raise SurveyError(f"{path}: {exc}") from None


def check_file_size(path: Path) -> None:
    size = path.stat().st_size
    if size > MAX_SURVEY_FILE_BYTES:
        raise SurveyError(f"{path}: {size} bytes is larger than the survey limit of "
                          f"{MAX_SURVEY_FILE_BYTES} bytes")


def array_dataset(path: Path, side: dict, rasterio, stack: ExitStack):
    """An in-memory raster of the array in ``path`` placed by its sidecar."""
    from affine import Affine

    if not side:
        raise SurveyError(f"{path}: an array needs a sidecar ({path.name}.json) giving "
                          "spacing, origin and crs")
    try:
        if path.suffix.lower() == ".png":
            from PIL import Image

            with Image.open(path) as im:
                a = np.asarray(im)
            if a.dtype != np.uint16 and a.dtype != np.int32:
                raise SurveyError(f"{path}: a height PNG must be 16-bit grey")
        else:
            loaded = np.load(path, allow_pickle=False)
            if path.suffix.lower() == ".npz":
                key = side.get("array", loaded.files[0] if loaded.files else None)
                if key not in loaded.files:
                    raise SurveyError(f"{path}: no array {key!r} in the .npz")
                loaded = loaded[key]
            a = np.asarray(loaded)
    except (OSError, ValueError, EOFError) as exc:
        raise SurveyError(f"{path}: not a readable array ({str(exc)[:120]})") from None
    if a.ndim != 2 or a.size == 0 or a.dtype.kind not in "iuf":
        raise SurveyError(f"{path}: an array of heights must be 2-D numbers, not "
                          f"{a.dtype} {a.shape}")
    try:
        dx, dy = (float(v) for v in side["spacing"])
        west, north = (float(v) for v in side["origin"])
        scale, offset = float(side.get("scale", 1.0)), float(side.get("offset", 0.0))
    except (KeyError, TypeError, ValueError):
        raise SurveyError(f"{path}: its sidecar needs spacing [dx, dy] and origin "
                          "[west, north] (numbers)") from None
    if not (dx > 0 and dy > 0):
        raise SurveyError(f"{path}: spacing must be positive")
    z = a.astype(np.float64) * scale + offset
    if "nodata" in side:
        z[a == side["nodata"]] = np.nan
    mem = stack.enter_context(rasterio.io.MemoryFile())
    with mem.open(driver="GTiff", width=a.shape[1], height=a.shape[0], count=1,
                  dtype="float64", nodata=np.nan, crs=None,
                  transform=Affine(dx, 0.0, west, 0.0, -dy, north)) as ds:
        ds.write(z, 1)
    return stack.enter_context(mem.open())  # read-only, as a warped view wants its source


def open_raster(path: Path, ds, side: dict, stack: ExitStack, rasterio) -> Source:
    t = ds.transform
    if abs(t.b) > 1e-12 or abs(t.d) > 1e-12:
        raise SurveyError(f"{path}: the pixel grid is rotated or sheared (transform "
                          f"{tuple(round(v, 6) for v in t[:6])}); warp it north-up first")
    if ds.width * ds.height > MAX_SURVEY_SAMPLES:
        raise SurveyError(f"{path}: {ds.width} x {ds.height} samples is more than the "
                          f"limit of {MAX_SURVEY_SAMPLES}")
    crs = source_crs(side.get("crs") or (ds.crs.to_wkt() if ds.crs else None), path,
                     "the raster")
    declared = side.get("vertical_unit") or (ds.units[0] if ds.units and ds.units[0]
                                             else None)
    factor = height_factor(crs, declared, path)
    nodata = ds.nodata
    if needs_utm(crs):
        from rasterio.enums import Resampling
        from rasterio.vrt import WarpedVRT
        from rasterio.warp import transform_bounds

        lon0, lat0, lon1, lat1 = transform_bounds(crs.to_wkt(), "EPSG:4326", *ds.bounds)
        crs = utm_of(crs, 0.5 * (lon0 + lon1), 0.5 * (lat0 + lat1))
        src_crs = side.get("crs") and rasterio.crs.CRS.from_user_input(side["crs"])
        nodata = np.nan if nodata is None else nodata
        ds = stack.enter_context(WarpedVRT(ds, src_crs=src_crs or None, crs=crs.to_wkt(),
                                           resampling=Resampling.max, nodata=nodata,
                                           dtype="float64"))
        t = ds.transform
    flip = t.e > 0  # rows going north: read and turned over
    rows, cols = ds.height, ds.width
    north = t.f + (rows * t.e if flip else 0.0)

    def read(r0: int, r1: int, c0: int = 0, c1: int | None = None) -> np.ndarray:
        from rasterio.windows import Window

        c1 = cols if c1 is None else c1
        a0, a1 = (rows - r1, rows - r0) if flip else (r0, r1)
        try:
            z = ds.read(1, window=Window(c0, a0, c1 - c0, a1 - a0), masked=True)
        except rasterio.errors.RasterioIOError as exc:
            raise SurveyError(f"{path}: cannot read rows {a0}-{a1} (truncated or damaged: "
                              f"{str(exc)[:100]})") from None
        z = np.ma.filled(z.astype(np.float64), np.nan) * factor
        return z[::-1] if flip else z

    grid = Grid(t.c, north, abs(t.a), abs(t.e), (rows, cols), read)
    b = (t.c, north - rows * abs(t.e), t.c + cols * abs(t.a), north)
    return Source(str(path), crs_name(crs), b, grid, None, rows * cols, None)


def nodata_share(grid: Grid) -> float:
    """The share of the raster's samples holding no data (read by windows)."""
    rows, cols = grid.shape
    step = max(1, SURVEY_WINDOW_SAMPLES // cols)
    bad = sum(int(np.isnan(grid.read(r, min(r + step, rows))).sum())
              for r in range(0, rows, step))
    return bad / (rows * cols)


def text_chunks(path: Path, lines: int) -> Iterator[np.ndarray]:
    """(n, 3) arrays of x, y, z from a text cloud, ``lines`` at a time (commas, spaces
    or tabs; lines starting with ``#`` or a letter skipped)."""
    with open(path, encoding="utf-8", errors="replace") as fh:
        while block := list(itertools.islice(fh, lines)):
            rows = [ln.replace(",", " ").split()[:3] for ln in block
                    if ln.strip() and not ln.lstrip()[0].isalpha() and ln[0] != "#"]
            try:
                a = np.array(rows, dtype=float).reshape(-1, 3)
            except ValueError:
                raise SurveyError(f"{path}: a line is not x, y, z numbers") from None
            yield a
