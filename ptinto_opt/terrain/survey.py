"""A surveyed surface as blocks (PTINTO.md section 9): import a raster, point cloud or
array into a :class:`~ptinto_opt.terrain.grid.Terrain` with its map frame, describe a
source, and write ``terrain.csv`` and ``terrain.json``.

The readers are :mod:`ptinto_opt.terrain.sources` and :mod:`ptinto_opt.terrain.clouds`,
the blocks :mod:`ptinto_opt.terrain.blocks`, the map frame
:mod:`ptinto_opt.terrain.georef`. They need the ``survey`` extra (rasterio, laspy, plyfile,
pyproj): ``pip install 'ptinto-opt[survey]'``.
"""

from __future__ import annotations

import hashlib
import math
from contextlib import ExitStack
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ptinto_opt.errors import SurveyError
from ptinto_opt.fileio import atomic_write_text, output_set
from ptinto_opt.input_limits import MAX_SURVEY_BLOCKS, SURVEY_WINDOW_SAMPLES
from ptinto_opt.terrain.blocks import Accumulator
from ptinto_opt.terrain.clouds import open_cloud
from ptinto_opt.terrain.georef import (
    ARRAY_SUFFIXES,
    CLOUD_SUFFIXES,
    require,
    terrain_json_text,
)
from ptinto_opt.terrain.grid import BLOCK, MapFrame, Terrain, terrain_csv_text
from ptinto_opt.terrain.sources import (
    Source,
    array_dataset,
    check_file_size,
    nodata_share,
    open_raster,
    sidecar,
)

IMPORT_FILES = ("terrain.csv", "terrain.json")


@dataclass(frozen=True)
class SurveyOptions:
    """How a survey becomes blocks.

    Attributes:
        origin_map: (E0, N0) [m] of block (0, 0)'s corner (snapped down to 50 cm); None
            for the lower-left corner of the data or region.
        region_map: (E0, N0, E1, N1) [m], the part of the data to import; None for all.
        max_roughness: the largest span of a foothold block's samples [m].
        min_valid_fraction: the least share of a foothold block's area with data.
        datum_m: z0 [m]; None for the lowest block height.
    """

    origin_map: tuple[float, float] | None = None
    region_map: tuple[float, float, float, float] | None = None
    max_roughness: float = 0.10
    min_valid_fraction: float = 0.5
    datum_m: float | None = None


@dataclass(frozen=True)
class Survey:
    """An imported survey: its terrain (with ``georef``) and the source it came from."""

    terrain: Terrain
    source: Source


def open_source(path: str | Path, stack: ExitStack) -> Source:
    """Open the survey source ``path``; its files stay open until ``stack`` closes."""
    path = Path(path)
    if not path.is_file():
        raise SurveyError(f"{path}: survey source not found")
    check_file_size(path)
    side = sidecar(path)
    suffix = path.suffix.lower()
    if suffix in CLOUD_SUFFIXES:
        return open_cloud(path, side)
    rasterio = require("rasterio")
    if suffix in ARRAY_SUFFIXES:
        ds = array_dataset(path, side, rasterio, stack)
    else:
        try:
            ds = stack.enter_context(rasterio.open(path))
        except rasterio.errors.RasterioIOError as exc:
            raise SurveyError(f"{path}: not a readable raster ({str(exc)[:120]})") from None
    return open_raster(path, ds, side, stack, rasterio)


def sha256_of(path: str | Path) -> str:
    """The SHA-256 of the file ``path`` (read 1 MiB at a time)."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        while chunk := fh.read(2**20):
            h.update(chunk)
    return h.hexdigest()


def block_window(src: Source, options: SurveyOptions) -> tuple[tuple[float, float],
                                                                tuple[int, int]]:
    """The origin (E0, N0) [m] and the shape (blocks east, blocks north) of the grid."""
    w, s, e, n = src.bounds
    if options.region_map is not None:
        r0, r1 = options.region_map[:2], options.region_map[2:]
        rw, rs, re_, rn = min(r0[0], r1[0]), min(r0[1], r1[1]), max(r0[0], r1[0]), max(
            r0[1], r1[1])
        if rw >= e or re_ <= w or rs >= n or rn <= s:
            raise SurveyError(f"{src.path}: the region ({rw:.2f}, {rs:.2f}) - ({re_:.2f}, "
                              f"{rn:.2f}) m lies outside the data ({w:.2f}, {s:.2f}) - "
                              f"({e:.2f}, {n:.2f}) m ({src.crs})")
        w, s, e, n = max(w, rw), max(s, rs), min(e, re_), min(n, rn)
    o = options.origin_map or (w, s)
    origin = (BLOCK * math.floor(o[0] / BLOCK + 1e-9), BLOCK * math.floor(o[1] / BLOCK + 1e-9))
    shape = (math.ceil((e - origin[0]) / BLOCK - 1e-9), math.ceil((n - origin[1]) / BLOCK - 1e-9))
    if shape[0] < 1 or shape[1] < 1:
        raise SurveyError(f"{src.path}: the origin ({origin[0]:.2f}, {origin[1]:.2f}) m lies "
                          f"beyond the data's north-east corner ({e:.2f}, {n:.2f}) m")
    if shape[0] * shape[1] > MAX_SURVEY_BLOCKS:
        raise SurveyError(f"{src.path}: {shape[0]} x {shape[1]} blocks is more than the "
                          f"survey limit of {MAX_SURVEY_BLOCKS} blocks (give --region-map)")
    return origin, shape


def accumulate(src: Source, origin: tuple[float, float], shape: tuple[int, int]
               ) -> Accumulator:
    """The per-block samples of ``src`` over the grid (read by windows or chunks)."""
    acc = Accumulator(origin, shape)
    if src.grid is None:
        for e, n, z in src.chunks():
            acc.add_points(e, n, z)
        return acc
    g = src.grid
    rows, cols = g.shape
    east1, north1 = origin[0] + shape[0] * BLOCK, origin[1] + shape[1] * BLOCK
    c0 = max(0, math.floor((origin[0] - g.west) / g.dx))
    c1 = min(cols, math.ceil((east1 - g.west) / g.dx))
    r0 = max(0, math.floor((g.north - north1) / g.dy))
    r1 = min(rows, math.ceil((g.north - origin[1]) / g.dy))
    step = max(1, SURVEY_WINDOW_SAMPLES // max(1, c1 - c0))
    for r in range(r0, r1, step):
        rb = min(r + step, r1)
        z = g.read(r, rb, c0, c1)[::-1]  # northward
        acc.add_raster(z, g.west + c0 * g.dx, g.north - rb * g.dy, g.dx, g.dy)
    return acc


def import_survey(path: str | Path, options: SurveyOptions | None = None) -> Survey:
    """The blocks of the survey source ``path`` (PTINTO.md section 9).

    Args:
        path: a raster, point cloud or array with its sidecar.
        options: origin, region, thresholds and datum; default :class:`SurveyOptions`.

    Returns:
        The survey: a terrain with no ground outside it, no default start or goal, and
        its map frame in ``terrain.georef``.

    Raises:
        SurveyError: the source cannot be read or made into blocks (one line).
    """
    options = options or SurveyOptions()
    if not (0.0 <= options.min_valid_fraction <= 1.0 and options.max_roughness >= 0.0):
        raise SurveyError("min valid fraction must be 0 to 1 and max roughness >= 0")
    with ExitStack() as stack:
        src = open_source(path, stack)
        origin, shape = block_window(src, options)
        acc = accumulate(src, origin, shape)
    cm, mask, z0 = acc.blocks(src.grid is None, options.max_roughness,
                              options.min_valid_fraction, options.datum_m, str(path))
    frame = MapFrame(src.crs, origin, z0, sha256_of(path),
                     round(options.max_roughness * 100, 6), options.min_valid_fraction)
    terrain = Terrain(cm, str(path), None, math.nan, mask, False, frame)
    return Survey(terrain, src)


def survey_info(path: str | Path, options: SurveyOptions | None = None) -> dict:
    """What ``terrain info`` prints: the CRS, extent [m], sample spacing [m], share of no
    data, and the block grid an import would make (size, height range [cm], no-foothold
    count)."""
    survey = import_survey(path, options)
    src, t = survey.source, survey.terrain
    with ExitStack() as stack:
        again = open_source(path, stack)
        share = nodata_share(again.grid) if again.grid is not None else None
    g = src.grid
    return {"source": str(path), "crs": src.crs, "extent_m": list(src.bounds),
            "spacing_m": [g.dx, g.dy] if g is not None else None,
            "samples": src.samples, "nodata_share": share,
            "blocks": list(t.heights_cm.shape), "origin_m": list(t.georef.origin_m),
            "datum_m": t.georef.datum_m,
            "height_cm": [int(t.heights_cm.min()), int(t.heights_cm.max())],
            "no_foothold_blocks": int(t.no_foothold.sum())}


def write_terrain_files(terrain: Terrain, where: Path) -> None:
    """Write ``terrain.csv`` and ``terrain.json`` of a survey into ``where`` (each file
    atomically)."""
    atomic_write_text(where / "terrain.csv", terrain_csv_text(terrain))
    atomic_write_text(where / "terrain.json", terrain_json_text(terrain.georef))


def write_import(terrain: Terrain, out: str | Path) -> Path:
    """Write the survey's blocks to the directory ``out`` as one unit (both files, or
    what it held before)."""
    with output_set(Path(out), IMPORT_FILES) as stage:
        write_terrain_files(terrain, stage)
    return Path(out)


def spans(terrain: Terrain) -> tuple[np.ndarray, np.ndarray]:
    """Map E and N [m] of the blocks' edges."""
    rows, cols = terrain.heights_cm.shape
    e0, n0 = terrain.georef.origin_m
    return e0 + BLOCK * np.arange(rows + 1), n0 + BLOCK * np.arange(cols + 1)
