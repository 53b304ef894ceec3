"""A walk on a surveyed river bank from a map start to a map goal: reached, certified on
the blocks the run wrote, and its GeoJSON the body path through the CRS."""

from __future__ import annotations

import json

import numpy as np
import pytest

pytest.importorskip("rasterio")
pyproj = pytest.importorskip("pyproj")

from survey_scenes import write_river_bank_tif  # noqa: E402

from ptinto_opt.cli import main  # noqa: E402
from ptinto_opt.robot.trajectory import read_csv  # noqa: E402
from ptinto_opt.terrain.ground import load_terrain  # noqa: E402
from ptinto_opt.verify.checker import check_trajectory  # noqa: E402


@pytest.mark.slow
def test_baseline_walks_the_river_bank_in_map_coordinates(tmp_path, capsys):
    write_river_bank_tif(tmp_path / "bank.tif")
    out = tmp_path / "run"
    code = main(["baseline", "--terrain", str(tmp_path / "bank.tif"), "--lift-cm", "25",
                 "--start-map", "400012.5,5000025", "--goal-map", "400017.5,5000025",
                 "--out", str(out), "--quiet"])
    assert code == 0, capsys.readouterr()
    record = json.loads((out / "summary.json").read_text())
    assert record["status"] == "reached" and record["checker_ok"]
    assert record["map"]["start_m"] == [400012.5, 5000025.0]
    assert record["map"]["end_m"][0] >= 400017.5
    assert {p.name for p in out.iterdir()} >= {"terrain.csv", "terrain.json",
                                                "path.geojson", "overview.png"}
    blocks = load_terrain(str(out / "terrain.csv"))  # with terrain.json: the survey
    assert not blocks.outside_is_ground and blocks.no_foothold.any()
    traj = read_csv(out / "trajectory.csv")
    assert check_trajectory(traj, blocks).ok
    assert not blocks.off_foothold(traj.feet_world[traj.supp]).any()
    gj = json.loads((out / "path.geojson").read_text())
    line = next(f for f in gj["features"] if f["properties"]["name"] == "body path")
    lonlat = np.array(line["geometry"]["coordinates"])
    t = pyproj.Transformer.from_crs(blocks.georef.crs, "EPSG:4326", always_xy=True)
    lon, lat = t.transform(traj.body_pos[:, 0] + blocks.georef.origin_m[0],
                           traj.body_pos[:, 1] + blocks.georef.origin_m[1])
    assert np.abs(lonlat - np.c_[lon, lat]).max() <= 1e-6
    holds = next(f for f in gj["features"] if f["properties"]["name"] == "supported footholds")
    assert holds["geometry"]["type"] == "MultiPoint" and len(holds["geometry"]["coordinates"])


def test_map_start_outside_the_survey_is_one_error_line(tmp_path, capsys):
    write_river_bank_tif(tmp_path / "bank.tif")
    code = main(["baseline", "--terrain", str(tmp_path / "bank.tif"),
                 "--start-map", "400010.6,5000025", "--goal-map", "400017.5,5000025",
                 "--out", str(tmp_path / "run"), "--quiet"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "outside the survey" in err[0]
    assert not (tmp_path / "run").exists()
    code = main(["baseline", "--terrain", str(tmp_path / "bank.tif"),
                 "--out", str(tmp_path / "run"), "--quiet"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "no start given" in err[0]
