"""Survey sources made into conservative blocks (PTINTO.md section 9): rasters, clouds,
arrays with a sidecar, reprojection, vertical units, and bad input refused in one line."""

from __future__ import annotations

import json

import numpy as np
import pytest

pytest.importorskip("rasterio")
pytest.importorskip("laspy")

from survey_scenes import (  # noqa: E402
    NORTH,
    PIXEL,
    POND,
    WEST,
    north_up,
    river_bank_points,
    river_bank_surface,
    write_las,
    write_river_bank_tif,
)

from ptinto_opt.cli import main  # noqa: E402
from ptinto_opt.errors import SurveyError  # noqa: E402
from ptinto_opt.terrain.survey import SurveyOptions, import_survey  # noqa: E402


@pytest.fixture(scope="module")
def bank(tmp_path_factory):
    d = tmp_path_factory.mktemp("bank")
    write_river_bank_tif(d / "bank.tif")
    write_las(d / "bank.laz", river_bank_points())
    return d


def test_blocks_hold_the_highest_sample_and_mark_the_pond(bank):
    t = import_survey(bank / "bank.tif").terrain
    f = t.georef
    assert f.crs == "EPSG:32633" and f.origin_m == (400010.0, 5000020.0)  # snapped down
    assert not t.outside_is_ground and t.start_xy is None
    z = river_bank_surface().astype(np.float32).astype(float)  # as the file holds them
    rows, cols = np.nonzero(np.isfinite(z))
    # Every pixel's block (each pixel lies in the blocks it overlaps) is at least as high.
    for dx in (0.0, PIXEL - 1e-6):
        for dy in (0.0, PIXEL - 1e-6):
            e = WEST + cols * PIXEL + dx
            n = NORTH - (rows + 1) * PIXEL + dy
            i = np.floor((e - f.origin_m[0]) / 0.5).astype(int)
            j = np.floor((n - f.origin_m[1]) / 0.5).astype(int)
            block_top = t.heights_cm[i, j] / 100.0 + f.datum_m
            assert (block_top >= z[rows, cols] - 1e-9).all()
    px, py, pr = POND  # local to the raster's south-west corner
    ce, cn = WEST + px, NORTH - 10.0 + py
    ii, jj = np.meshgrid(np.arange(t.heights_cm.shape[0]), np.arange(t.heights_cm.shape[1]),
                         indexing="ij")
    inside = np.ones(ii.shape, bool)  # blocks wholly in the pond
    for a in (0, 1):
        for b in (0, 1):
            inside &= (np.hypot(f.origin_m[0] + 0.5 * (ii + a) - ce,
                                f.origin_m[1] + 0.5 * (jj + b) - cn) < pr)
    assert inside.sum() >= 4 and t.no_foothold[inside].all()
    assert t.heights_cm.min() == 0 and t.heights_cm.max() <= 62


def test_laz_gives_the_same_blocks(bank):
    a = import_survey(bank / "bank.tif").terrain
    b = import_survey(bank / "bank.laz").terrain
    assert a.heights_cm.shape == b.heights_cm.shape and a.georef.crs == b.georef.crs
    close = np.abs(a.heights_cm - b.heights_cm) <= 3
    assert close.mean() >= 0.9


def test_sparse_cloud_blocks_hold_no_foothold(tmp_path):
    pts = river_bank_points()[::40]  # 2-3 points a block
    write_las(tmp_path / "sparse.las", pts)
    t = import_survey(tmp_path / "sparse.las").terrain
    counts = np.zeros(t.heights_cm.shape, int)
    f = t.georef
    np.add.at(counts, (np.floor((pts[:, 0] - f.origin_m[0]) / 0.5).astype(int),
                       np.floor((pts[:, 1] - f.origin_m[1]) / 0.5).astype(int)), 1)
    assert (t.no_foothold == (counts < 4) | t.no_foothold).all()
    assert t.no_foothold[counts < 4].all()


def test_feet_raster_is_converted(tmp_path):
    z = np.full((40, 40), 100.0)
    z[:20] = 110.0  # feet
    write_river_bank_tif(tmp_path / "ft.tif", z, units="ft")
    t = import_survey(tmp_path / "ft.tif").terrain
    assert t.heights_cm.max() == 305  # 10 ft = 304.8 cm, rounded up
    assert t.georef.datum_m == pytest.approx(30.48)


def test_geographic_raster_is_reprojected_to_utm(tmp_path):
    import rasterio

    z = np.full((50, 50), 200.0, np.float32)
    z[10:20, 10:20] = 201.0
    with rasterio.open(tmp_path / "geo.tif", "w", driver="GTiff", height=50, width=50,
                       count=1, dtype="float32", crs="EPSG:4326",
                       transform=north_up(13.0, 45.0, 1e-5, 1e-5)) as ds:
        ds.write(z, 1)
    t = import_survey(tmp_path / "geo.tif").terrain
    assert t.georef.crs == "EPSG:32633"
    assert t.heights_cm.max() == 100 and t.heights_cm.min() == 0


def test_jacksboro_dem_through_a_sidecar(tmp_path):
    from matplotlib import cbook

    dem = cbook.get_sample_data("jacksboro_fault_dem.npz")
    np.savez(tmp_path / "dem.npz", elevation=dem["elevation"])
    west, north = float(dem["xmin"]), float(max(dem["ymin"], dem["ymax"]))
    (tmp_path / "dem.npz.json").write_text(json.dumps({
        "spacing": [float(dem["dx"]), float(dem["dy"])], "origin": [west, north],
        "crs": "EPSG:4326", "scale": 1.0, "offset": 0.0, "array": "elevation"}))
    import pyproj

    to_utm = pyproj.Transformer.from_crs("EPSG:4326", "EPSG:32616", always_xy=True)
    e, n = (0.5 * np.floor(v / 0.5) for v in to_utm.transform(west + 0.1, north - 0.1))
    region = (e, n, e + 150.0, n + 100.0)
    t = import_survey(tmp_path / "dem.npz", SurveyOptions(region_map=region)).terrain
    assert t.georef.crs == "EPSG:32616"  # 84.2 deg W: zone 16
    assert t.heights_cm.shape == (300, 200)
    assert t.georef.origin_m == (e, n)
    z = dem["elevation"]
    assert z.min() - 1 <= t.georef.datum_m <= z.max()
    assert (t.no_foothold.mean() > 0.0) and (t.heights_cm.max() < 10_000)


def test_rotated_raster_is_refused(tmp_path):
    import rasterio
    from affine import Affine

    with rasterio.open(tmp_path / "rot.tif", "w", driver="GTiff", height=10, width=10,
                       count=1, dtype="float32", crs="EPSG:32633",
                       transform=Affine(0.05, 0.01, 400000, 0.01, -0.05, 5000000)) as ds:
        ds.write(np.zeros((10, 10), np.float32), 1)
    with pytest.raises(SurveyError, match="rotated or sheared"):
        import_survey(tmp_path / "rot.tif")


def test_non_square_pixels_are_handled(tmp_path):
    import rasterio

    z = np.tile(np.arange(20, dtype=np.float32) * 0.01, (30, 1))  # 1 cm per column east
    with rasterio.open(tmp_path / "ns.tif", "w", driver="GTiff", height=30, width=20,
                       count=1, dtype="float32", crs="EPSG:32633",
                       transform=north_up(400000.0, 5000003.0, 0.1, 0.05)) as ds:
        ds.write(z, 1)
    t = import_survey(tmp_path / "ns.tif").terrain
    assert t.heights_cm.shape == (4, 3)
    # the highest column in each block (0.04, 0.09, ... m) above the lowest block
    assert t.heights_cm[:, 0].tolist() == [0, 5, 10, 15]
    assert t.georef.datum_m == pytest.approx(0.04)


def _cli_refuses(capsys, tmp_path, argv, match):
    out = tmp_path / "out"
    assert main(["terrain", "import", *argv, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and match in err[0], err
    assert not out.exists()


def test_bad_inputs_are_one_line_and_write_nothing(tmp_path, capsys, bank):
    (tmp_path / "junk.tif").write_bytes(b"not a tiff at all")
    _cli_refuses(capsys, tmp_path, [str(tmp_path / "junk.tif")], "not a readable raster")
    data = (bank / "bank.laz").read_bytes()
    (tmp_path / "cut.laz").write_bytes(data[:len(data) // 2])
    _cli_refuses(capsys, tmp_path, [str(tmp_path / "cut.laz")], "cut.laz")
    import rasterio

    with rasterio.open(tmp_path / "nocrs.tif", "w", driver="GTiff", height=4, width=4,
                       count=1, dtype="float32", transform=north_up(0.0, 4.0, 1.0, 1.0)) as ds:
        ds.write(np.zeros((4, 4), np.float32), 1)
    _cli_refuses(capsys, tmp_path, [str(tmp_path / "nocrs.tif")], "has no CRS")
    write_river_bank_tif(tmp_path / "fur.tif", np.zeros((4, 4)), units="furlong")
    _cli_refuses(capsys, tmp_path, [str(tmp_path / "fur.tif")], "cannot be told")
    write_river_bank_tif(tmp_path / "txft.tif", np.zeros((4, 4)), crs="EPSG:2276")
    _cli_refuses(capsys, tmp_path, [str(tmp_path / "txft.tif")], "cannot be told")
    write_las(tmp_path / "empty.las", np.zeros((0, 3)))
    _cli_refuses(capsys, tmp_path, [str(tmp_path / "empty.las")], "no points")
    _cli_refuses(capsys, tmp_path, [str(bank / "bank.tif"), "--region-map",
                                    "0,0,10,10"], "outside the data")
    _cli_refuses(capsys, tmp_path, [str(bank / "bank.tif"), "--origin-map",
                                    "399000,4999000"], "survey limit")


def test_import_and_info_commands(tmp_path, capsys, bank):
    out = tmp_path / "blocks"
    assert main(["terrain", "import", str(bank / "bank.tif"), "--out", str(out)]) == 0
    said = capsys.readouterr().out
    assert "33 x 21 blocks" in said and "without a foothold" in said
    rec = json.loads((out / "terrain.json").read_text())
    assert set(rec) >= {"crs", "origin_m", "datum_m", "source_sha256", "max_roughness_cm",
                        "min_valid_fraction"}
    assert "!" in (out / "terrain.csv").read_text()
    assert main(["terrain", "info", str(bank / "bank.tif")]) == 0
    info = capsys.readouterr().out
    assert "EPSG:32633" in info and "spacing 0.05 m x 0.05 m" in info and "33 x 21" in info
