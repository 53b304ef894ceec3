"""The parts of a survey import, each on its own: block indices and the terrain CSV's
``!`` blocks, holes filled from their rim, text clouds read in chunks (in a geographic CRS
too), and the GeoJSON of a path."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pyproj")

from ptinto_opt.terrain.blocks import fill_holes  # noqa: E402
from ptinto_opt.terrain.clouds import open_cloud  # noqa: E402
from ptinto_opt.terrain.georef import is_survey_source, path_geojson  # noqa: E402
from ptinto_opt.terrain.grid import MapFrame, block_index, terrain_csv_text  # noqa: E402
from ptinto_opt.terrain.ground import read_terrain_csv  # noqa: E402
from ptinto_opt.terrain.sources import text_chunks  # noqa: E402


def test_block_index_puts_an_edge_in_the_block_that_starts_there():
    assert block_index(0.49) == 0 and block_index(0.5) == 1
    assert block_index(1.9799999999999311 + 0.02) == 4
    np.testing.assert_array_equal(block_index(np.array([-0.01, 0.0, 0.99])), [-1, 0, 1])


def test_no_foothold_blocks_survive_the_terrain_csv(tmp_path):
    path = tmp_path / "terrain.csv"
    path.write_text("0,5,37!\n10!,0,0\n")
    terrain = read_terrain_csv(path)
    assert terrain.no_foothold.sum() == 2
    path.write_text(terrain_csv_text(terrain))
    again = read_terrain_csv(path)
    np.testing.assert_array_equal(again.no_foothold, terrain.no_foothold)
    np.testing.assert_array_equal(again.heights, terrain.heights)


def test_a_hole_takes_the_highest_height_of_its_rim():
    cm = np.array([[10, 20, 30], [40, 0, 50], [60, 70, 80]])
    has = np.ones_like(cm, dtype=bool)
    has[1, 1] = False
    out = fill_holes(cm, has)
    assert out[1, 1] == 80 and (out[has] == cm[has]).all()
    wide = np.zeros((5, 5), dtype=int)
    known = np.zeros((5, 5), dtype=bool)
    wide[0, 0], known[0, 0] = 7, True
    assert (fill_holes(wide, known) == 7).all()  # grown inward until every block has one


def test_a_text_cloud_is_read_in_chunks_and_a_bad_line_is_refused(tmp_path):
    path = tmp_path / "c.xyz"
    path.write_text("# x y z\n1,2,3\n4 5 6\n\n7\t8\t9\n")
    chunks = list(text_chunks(path, 2))
    np.testing.assert_array_equal(np.vstack(chunks), [[1, 2, 3], [4, 5, 6], [7, 8, 9]])
    path.write_text("1,2,3\n4,five,6\n")
    from ptinto_opt.errors import SurveyError

    with pytest.raises(SurveyError, match="not x, y, z numbers"):
        list(text_chunks(path, 10))


def test_a_geographic_cloud_is_read_in_utm_metres(tmp_path):
    path = tmp_path / "c.xyz"
    lon, lat = -6.95, 37.27  # the Tinto at Niebla
    d = 1e-5  # [deg] about 1 m
    path.write_text("".join(f"{lon + i * d},{lat + j * d},{i + j}\n"
                            for i in range(3) for j in range(3)))
    source = open_cloud(path, {"crs": "EPSG:4326"})
    assert source.crs == "EPSG:32629"  # UTM zone 29 N
    e, n, z = (np.concatenate(v) for v in zip(*source.chunks(), strict=True))
    east = np.hypot(e[6] - e[0], n[6] - n[0])  # (0, 0) to (2, 0): 2d of longitude
    north = np.hypot(e[2] - e[0], n[2] - n[0])  # (0, 0) to (0, 2): 2d of latitude
    assert east == pytest.approx(2 * d * 111_320 * np.cos(np.radians(lat)), rel=0.01)
    assert north == pytest.approx(2 * d * 110_900, rel=0.01)
    assert z.max() == 4.0


def test_geojson_positions_are_wgs84_of_the_map_points():
    frame = MapFrame("EPSG:32629", (700_000.0, 4_128_000.0), 10.0)
    doc = path_geojson(frame, np.array([[0.0, 0.0], [1.0, 0.0]]), np.array([[0.5, 0.5]]))
    line, points = doc["features"]
    assert line["geometry"]["type"] == "LineString"
    assert points["properties"]["name"] == "supported footholds"
    (lon0, lat0), (lon1, lat1) = line["geometry"]["coordinates"]
    assert lon1 > lon0 and abs(lat1 - lat0) < 1e-6  # 1 m east
    assert is_survey_source("bank.TIF") and not is_survey_source("random:3")
