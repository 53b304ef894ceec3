"""The optimiser's plan on the surveyed river bank (PTINTO.md section 9): from a map start
to a map goal around a boulder, reached, certified on the blocks it wrote (no supported
foot on a ``!`` block), every block at least as high as the samples in it, the pond
marked, path.geojson the body path through the CRS, the LAZ's blocks within 3 cm; and
``compare`` and ``run`` on a survey writing what ``plan`` writes."""

from __future__ import annotations

import json

import numpy as np
import pytest

pytest.importorskip("rasterio")
pytest.importorskip("laspy")
pyproj = pytest.importorskip("pyproj")

from survey_scenes import (  # noqa: E402
    NORTH,
    PIXEL,
    POND,
    WEST,
    river_bank_points,
    river_bank_surface,
    write_las,
    write_river_bank_tif,
)

from ptinto_opt.cli import main  # noqa: E402
from ptinto_opt.robot.trajectory import read_csv  # noqa: E402
from ptinto_opt.terrain.ground import load_terrain  # noqa: E402
from ptinto_opt.terrain.survey import import_survey  # noqa: E402
from ptinto_opt.verify.checker import check_trajectory  # noqa: E402

START, GOAL = (400011.5, 5000022.5), (400016.5, 5000022.5)  # a boulder lies between
SURVEY_FILES = {"terrain.csv", "terrain.json", "path.geojson", "overview.png"}


@pytest.fixture(scope="module")
def planned(tmp_path_factory):
    d = tmp_path_factory.mktemp("bank_plan")
    write_river_bank_tif(d / "bank.tif")
    write_las(d / "bank.laz", river_bank_points())
    code = main(["plan", "--terrain", str(d / "bank.tif"),
                 "--start-map", f"{START[0]},{START[1]}", "--goal-map",
                 f"{GOAL[0]},{GOAL[1]}", "--out", str(d / "run"), "--quiet"])
    assert code == 0
    return d


@pytest.mark.slow
def test_plan_reaches_the_map_goal_and_is_certified_on_its_blocks(planned):
    out = planned / "run"
    record = json.loads((out / "summary.json").read_text())
    assert record["status"] == "reached" and record["checker_ok"]
    assert record["map"]["start_m"] == list(START) and record["map"]["goal_m"] == list(GOAL)
    assert np.hypot(*(np.array(record["map"]["end_m"]) - GOAL)) <= 0.25
    assert record["route"] and {p.name for p in out.iterdir()} >= SURVEY_FILES | {
        "route.geojson"}
    blocks = load_terrain(str(out / "terrain.csv"))  # with terrain.json: the survey
    assert not blocks.outside_is_ground
    traj = read_csv(out / "trajectory.csv")
    report = check_trajectory(traj, blocks)
    assert report.ok, report
    assert not blocks.off_foothold(traj.feet_world[traj.supp]).any()


@pytest.mark.slow
def test_written_blocks_hold_every_sample_and_mark_the_pond(planned):
    blocks = load_terrain(str(planned / "run" / "terrain.csv"))
    f = blocks.georef
    z = river_bank_surface().astype(np.float32).astype(float)
    rows, cols = np.nonzero(np.isfinite(z))
    for dx in (0.0, PIXEL - 1e-6):  # each pixel's corners: every block it overlaps
        for dy in (0.0, PIXEL - 1e-6):
            i = np.floor((WEST + cols * PIXEL + dx - f.origin_m[0]) / 0.5).astype(int)
            j = np.floor((NORTH - (rows + 1) * PIXEL + dy - f.origin_m[1]) / 0.5).astype(int)
            assert (blocks.heights_cm[i, j] / 100 + f.datum_m >= z[rows, cols] - 1e-9).all()
    px, py, pr = POND
    ce, cn = WEST + px - f.origin_m[0], NORTH - 10.0 + py - f.origin_m[1]
    ii, jj = np.indices(blocks.heights_cm.shape)
    inside = np.ones(ii.shape, bool)  # the blocks wholly in the pond
    for a in (0, 1):
        for b in (0, 1):
            inside &= np.hypot(0.5 * (ii + a) - ce, 0.5 * (jj + b) - cn) < pr
    assert inside.sum() >= 4 and blocks.no_foothold[inside].all()


@pytest.mark.slow
def test_geojson_is_the_body_path_and_the_laz_gives_the_same_blocks(planned):
    out = planned / "run"
    blocks = load_terrain(str(out / "terrain.csv"))
    traj = read_csv(out / "trajectory.csv")
    gj = json.loads((out / "path.geojson").read_text())
    line = next(f for f in gj["features"] if f["properties"]["name"] == "body path")
    to_ll = pyproj.Transformer.from_crs(blocks.georef.crs, "EPSG:4326", always_xy=True)
    lon, lat = to_ll.transform(*blocks.georef.to_map(traj.body_pos[:, 0], traj.body_pos[:, 1]))
    assert np.abs(np.array(line["geometry"]["coordinates"]) - np.c_[lon, lat]).max() <= 1e-6
    laz = import_survey(planned / "bank.laz").terrain
    assert laz.heights_cm.shape == blocks.heights_cm.shape
    assert laz.georef.origin_m == blocks.georef.origin_m
    assert (np.abs(laz.heights_cm - blocks.heights_cm) <= 3).mean() >= 0.9


@pytest.mark.slow
def test_compare_and_run_on_a_survey_write_what_plan_writes(planned, tmp_path):
    args = ["--terrain", str(planned / "bank.tif"), "--start-map", f"{START[0]},{START[1]}",
            "--quiet"]
    assert main(["compare", *args, "--goal-map", f"{GOAL[0]},{GOAL[1]}", "--paces", "12",
                 "--out", str(tmp_path / "cmp")]) in (0, 1)
    for method in ("optimised", "baseline", "baseline_lift25"):
        d = tmp_path / "cmp" / method
        assert {p.name for p in d.iterdir()} >= SURVEY_FILES, method
        rec = json.loads((d / "summary.json").read_text())
        assert rec["map"]["start_m"] == list(START)
        assert str(d / "path.geojson") in rec["files"]
    assert (tmp_path / "cmp" / "optimised" / "route.geojson").is_file()
    (tmp_path / "walk.txt").write_text("walk 2\nbaseline 1 lift=25\n")
    assert main(["run", str(tmp_path / "walk.txt"), *args, "--out",
                 str(tmp_path / "list")]) == 0
    rec = json.loads((tmp_path / "list" / "summary.json").read_text())
    assert {p.name for p in (tmp_path / "list").iterdir()} >= SURVEY_FILES
    assert rec["map"]["start_m"] == list(START) and rec["checker_ok"]
