"""A survey's place on the map (PTINTO.md section 9): ``terrain.json``, the CRS helpers
(a geographic CRS to its UTM zone, vertical units) and the GeoJSON of a run.

pyproj is imported where a CRS is used, so reading a ``terrain.json`` needs none of the
``survey`` extra.
"""

from __future__ import annotations

import json
import math

import numpy as np

from ptinto_opt.errors import SurveyError, TerrainError
from ptinto_opt.input_limits import MAX_SURVEY_JSON_BYTES
from ptinto_opt.jsonio import read_json
from ptinto_opt.terrain.grid import MapFrame

# File name endings read as a survey source (anything else is a terrain CSV).
RASTER_SUFFIXES = (".tif", ".tiff", ".vrt", ".img", ".asc", ".dem", ".hgt", ".bil", ".nc")
CLOUD_SUFFIXES = (".las", ".laz", ".ply", ".xyz", ".pts")
ARRAY_SUFFIXES = (".npy", ".npz", ".png")
SURVEY_SUFFIXES = RASTER_SUFFIXES + CLOUD_SUFFIXES + ARRAY_SUFFIXES
EXTRA_HINT = "pip install 'ptinto-opt[survey]'"
GEOJSON_DECIMALS = 7  # [deg] longitude and latitude in path.geojson (about 1 cm)


def is_survey_source(spec: str) -> bool:
    """Whether the terrain spec ``spec`` names a survey source by its file name ending."""
    return spec.lower().endswith(SURVEY_SUFFIXES)


def require(module: str):
    """The module ``module`` of the ``survey`` extra, or SurveyError naming the install."""
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError:
        raise SurveyError(f"reading a survey needs {module.split('.')[0]}: "
                          f"{EXTRA_HINT}") from None


def frame_record(frame: MapFrame) -> dict:
    """The ``terrain.json`` record of ``frame`` (section 9's keys)."""
    return {"crs": frame.crs, "origin_m": [frame.origin_m[0], frame.origin_m[1]],
            "datum_m": frame.datum_m, "source_sha256": frame.source_sha256,
            "max_roughness_cm": frame.max_roughness_cm,
            "min_valid_fraction": frame.min_valid_fraction}


def terrain_json_text(frame: MapFrame) -> str:
    """The text of ``terrain.json`` for ``frame``."""
    return json.dumps(frame_record(frame), indent=2) + "\n"


def read_terrain_json(path) -> MapFrame:
    """The map frame in the ``terrain.json`` at ``path``; TerrainError naming the key that
    is missing or wrong."""
    data = read_json(path, "terrain.json", TerrainError, MAX_SURVEY_JSON_BYTES)
    if not isinstance(data, dict):
        raise TerrainError(f"{path}: terrain.json is not an object")

    def number(key: str) -> float:
        v = data.get(key)
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise TerrainError(f"{path}: {key} must be a finite number")
        return float(v)

    origin = data.get("origin_m")
    if not (isinstance(origin, list) and len(origin) == 2 and all(
            isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
            for v in origin)):
        raise TerrainError(f"{path}: origin_m must be [E0, N0] in metres")
    if not isinstance(data.get("crs"), str) or not data["crs"]:
        raise TerrainError(f"{path}: crs must be a string (EPSG:n or WKT)")
    return MapFrame(data["crs"], (float(origin[0]), float(origin[1])), number("datum_m"),
                    str(data.get("source_sha256", "")), number("max_roughness_cm"),
                    number("min_valid_fraction"))


def crs_name(crs) -> str:
    """"EPSG:n" for a pyproj CRS with a code, else its WKT."""
    code = crs.to_epsg()
    return f"EPSG:{code}" if code else crs.to_wkt()


def utm_of(crs, lon: float, lat: float):
    """The UTM zone's CRS (WGS 84) holding the geographic point (lon, lat) [deg]."""
    pyproj = require("pyproj")
    zone = int((lon + 180.0) // 6.0) % 60 + 1
    return pyproj.CRS.from_epsg((32600 if lat >= 0 else 32700) + zone)


def vertical_factor(crs, declared: str | None = None) -> float:
    """Metres per height unit of a survey: from ``declared`` ("m", "ft", "us-ft") or the
    CRS's vertical axis; SurveyError when the CRS has a vertical axis in an unknown unit.
    A CRS without a vertical axis (and nothing declared) gives metres: heights are
    metres above a datum unless said otherwise (PTINTO.md section 9)."""
    units = {"m": 1.0, "metre": 1.0, "meter": 1.0, "ft": 0.3048, "foot": 0.3048,
             "us-ft": 1200 / 3937, "us survey foot": 1200 / 3937}
    if declared is not None:
        if declared.lower() not in units:
            raise SurveyError(f"height unit {declared!r} cannot be told (m, ft or us-ft)")
        return units[declared.lower()]
    if crs is None:
        return 1.0
    for axis in crs.axis_info:
        if axis.direction.lower() == "up":
            factor = axis.unit_conversion_factor
            if not factor or not math.isfinite(factor):
                raise SurveyError(f"the vertical unit {axis.unit_name!r} of the CRS cannot "
                                  "be told")
            return float(factor)
    return 1.0


def _lonlat(frame: MapFrame, x, y) -> tuple[np.ndarray, np.ndarray]:
    """WGS 84 longitude and latitude [deg] of local points (x, y) [m]."""
    pyproj = require("pyproj")
    t = pyproj.Transformer.from_crs(frame.crs, "EPSG:4326", always_xy=True)
    e, n = frame.to_map(np.asarray(x, float), np.asarray(y, float))
    lon, lat = t.transform(e, n)
    return np.round(np.asarray(lon), GEOJSON_DECIMALS), np.round(np.asarray(lat),
                                                                 GEOJSON_DECIMALS)


def path_geojson(frame: MapFrame, body_xy: np.ndarray, footholds_xy: np.ndarray) -> dict:
    """The FeatureCollection of path.geojson (RFC 7946): the body path (local (N, 2) [m])
    as a LineString, the supported footholds ((M, 2) [m]) as a MultiPoint."""
    feats = []
    for name, kind, pts in (("body path", "LineString", body_xy),
                            ("supported footholds", "MultiPoint", footholds_xy)):
        pts = np.asarray(pts, float).reshape(-1, 2)
        lon, lat = _lonlat(frame, pts[:, 0], pts[:, 1])
        coords = [[float(a), float(b)] for a, b in zip(lon, lat, strict=True)]
        if kind == "LineString" and len(coords) == 1:
            coords = coords * 2  # a LineString holds two positions at least
        feats.append({"type": "Feature", "properties": {"name": name},
                      "geometry": {"type": kind, "coordinates": coords}})
    return {"type": "FeatureCollection", "features": feats}


def route_geojson(frame: MapFrame, route_xy: np.ndarray) -> dict:
    """The FeatureCollection of route.geojson: the route (local (N, 2) [m]) as a
    LineString."""
    pts = np.asarray(route_xy, float).reshape(-1, 2)
    lon, lat = _lonlat(frame, pts[:, 0], pts[:, 1])
    coords = [[float(a), float(b)] for a, b in zip(lon, lat, strict=True)]
    coords = coords * 2 if len(coords) == 1 else coords
    return {"type": "FeatureCollection", "features": [
        {"type": "Feature", "properties": {"name": "route"},
         "geometry": {"type": "LineString", "coordinates": coords}}]}
