"""Point-cloud survey sources: LAS and LAZ (laspy, read by chunks), PLY (plyfile) and
x,y,z text, each as chunks of points in a projected map CRS in metres (a geographic CRS,
or one in feet, transformed to its UTM zone)."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import numpy as np

from ptinto_opt.errors import SurveyError
from ptinto_opt.input_limits import MAX_SURVEY_SAMPLES, SURVEY_WINDOW_SAMPLES
from ptinto_opt.terrain.georef import crs_name, require, utm_of
from ptinto_opt.terrain.sources import (
    Chunk,
    Source,
    height_factor,
    needs_utm,
    source_crs,
    text_chunks,
)


def _las_reader(path: Path):
    laspy = require("laspy")
    try:
        return laspy.open(path)
    except (laspy.errors.LaspyException, OSError, ValueError) as exc:
        raise SurveyError(f"{path}: not a readable LAS/LAZ file ({str(exc)[:120]})") from None


def open_cloud(path: Path, side: dict) -> Source:
    """The cloud in ``path`` as a :class:`Source` (its CRS from the file or ``side``)."""
    suffix = path.suffix.lower()
    if suffix in (".las", ".laz"):
        with _las_reader(path) as reader:
            h = reader.header
            count = int(h.point_count)
            try:
                file_crs = h.parse_crs()
            except (ValueError, KeyError, IndexError, RuntimeError):  # a VLR it cannot read
                file_crs = None
        crs_text = side.get("crs") or (file_crs.to_wkt() if file_crs is not None else None)

        def raw() -> Iterator[np.ndarray]:
            with _las_reader(path) as r:
                try:
                    for pts in r.chunk_iterator(SURVEY_WINDOW_SAMPLES):
                        yield np.c_[np.asarray(pts.x), np.asarray(pts.y), np.asarray(pts.z)]
                except (ValueError, OSError, RuntimeError) as exc:
                    raise SurveyError(f"{path}: truncated or unreadable points "
                                      f"({str(exc)[:100]})") from None
    elif suffix == ".ply":
        plyfile = require("plyfile")
        try:
            ply = plyfile.PlyData.read(str(path))
            v = ply["vertex"]
            xyz = np.c_[v["x"], v["y"], v["z"]].astype(float)
        except (ValueError, KeyError, OSError, plyfile.PlyParseError) as exc:
            raise SurveyError(f"{path}: not a readable PLY cloud ({str(exc)[:120]})") from None
        count, crs_text = len(xyz), side.get("crs")

        def raw() -> Iterator[np.ndarray]:
            for k in range(0, len(xyz), SURVEY_WINDOW_SAMPLES):
                yield xyz[k:k + SURVEY_WINDOW_SAMPLES]
    else:
        crs_text = side.get("crs")
        count = sum(len(c) for c in text_chunks(path, SURVEY_WINDOW_SAMPLES))

        def raw() -> Iterator[np.ndarray]:
            yield from text_chunks(path, SURVEY_WINDOW_SAMPLES)
    if count == 0:
        raise SurveyError(f"{path}: the cloud holds no points")
    if count > MAX_SURVEY_SAMPLES:
        raise SurveyError(f"{path}: {count} points is more than the limit of "
                          f"{MAX_SURVEY_SAMPLES}")
    crs = source_crs(crs_text, path, "the cloud")
    factor = height_factor(crs, side.get("vertical_unit"), path)
    transform = None
    if needs_utm(crs):
        pyproj = require("pyproj")
        first = next(raw())
        to_ll = pyproj.Transformer.from_crs(crs, "EPSG:4326", always_xy=True)
        lon, lat = to_ll.transform(first[:, 0].mean(), first[:, 1].mean())
        utm = utm_of(crs, float(lon), float(lat))
        transform = pyproj.Transformer.from_crs(crs, utm, always_xy=True)
        crs = utm

    def chunks() -> Iterator[Chunk]:
        for a in raw():
            ok = np.isfinite(a).all(axis=1)
            a = a[ok]
            e, n = (a[:, 0], a[:, 1]) if transform is None else transform.transform(
                a[:, 0], a[:, 1])
            yield np.asarray(e, float), np.asarray(n, float), a[:, 2] * factor

    lo = np.array([np.inf, np.inf])
    hi = -lo
    for e, n, _ in chunks():  # the bounds in map metres (one pass)
        if e.size:
            lo = np.minimum(lo, [e.min(), n.min()])
            hi = np.maximum(hi, [e.max(), n.max()])
    if not np.isfinite(lo).all():
        raise SurveyError(f"{path}: the cloud holds no finite points")
    return Source(str(path), crs_name(crs), (lo[0], lo[1], hi[0], hi[1]), None, chunks,
                  count, None)
