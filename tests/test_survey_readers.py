"""The PLY and x,y,z text readers (PTINTO.md section 9): the river bank's points written
as each, made into the same blocks as its LAZ cloud; a missing CRS or a bad line refused."""

from __future__ import annotations

import json

import numpy as np
import pytest

pytest.importorskip("rasterio")
pytest.importorskip("laspy")
plyfile = pytest.importorskip("plyfile")

from survey_scenes import river_bank_points, write_las  # noqa: E402

from ptinto_opt.errors import SurveyError  # noqa: E402
from ptinto_opt.terrain.survey import import_survey  # noqa: E402


def _write_ply(path, pts: np.ndarray, text: bool = False) -> None:
    vertex = np.array([tuple(p) for p in pts],
                      dtype=[("x", "f8"), ("y", "f8"), ("z", "f4")])
    el = plyfile.PlyElement.describe(vertex, "vertex")
    plyfile.PlyData([el], text=text).write(str(path))


def _crs_sidecar(path, crs: str = "EPSG:32633") -> None:
    (path.parent / (path.name + ".json")).write_text(json.dumps({"crs": crs}))


@pytest.fixture(scope="module")
def laz_blocks(tmp_path_factory):
    d = tmp_path_factory.mktemp("laz")
    write_las(d / "bank.laz", river_bank_points())
    return import_survey(d / "bank.laz").terrain


def test_ply_cloud_gives_the_laz_blocks(tmp_path, laz_blocks):
    pts = river_bank_points()
    _write_ply(tmp_path / "bank.ply", pts)
    _crs_sidecar(tmp_path / "bank.ply")
    t = import_survey(tmp_path / "bank.ply").terrain
    assert t.georef.crs == "EPSG:32633"
    assert t.georef.origin_m == laz_blocks.georef.origin_m
    assert t.heights_cm.shape == laz_blocks.heights_cm.shape
    # The LAZ holds mm; the PLY float32 heights: within 1 cm, marks alike.
    assert np.abs(t.heights_cm - laz_blocks.heights_cm).max() <= 1
    assert (t.no_foothold == laz_blocks.no_foothold).all()


def test_ascii_ply_reads_like_binary(tmp_path):
    pts = river_bank_points()[:2000]
    _write_ply(tmp_path / "a.ply", pts, text=True)
    _write_ply(tmp_path / "b.ply", pts)
    for name in ("a.ply", "b.ply"):
        _crs_sidecar(tmp_path / name)
    a = import_survey(tmp_path / "a.ply").terrain
    b = import_survey(tmp_path / "b.ply").terrain
    assert (a.heights_cm == b.heights_cm).all() and (a.no_foothold == b.no_foothold).all()
    assert (a.georef.origin_m, a.georef.datum_m) == (b.georef.origin_m, b.georef.datum_m)


def test_xyz_text_gives_the_laz_blocks(tmp_path, laz_blocks):
    pts = river_bank_points()
    lines = ["# river bank, UTM 33N", "x,y,z"]  # a comment and a header line are skipped
    lines += [f"{e:.3f},{n:.3f},{z:.3f}" for e, n, z in pts[::2]]
    lines += [f"{e:.3f}\t{n:.3f} {z:.3f}" for e, n, z in pts[1::2]]  # tabs and spaces
    (tmp_path / "bank.xyz").write_text("\n".join(lines) + "\n\n")
    _crs_sidecar(tmp_path / "bank.xyz")
    t = import_survey(tmp_path / "bank.xyz").terrain
    assert t.heights_cm.shape == laz_blocks.heights_cm.shape
    assert (t.heights_cm == laz_blocks.heights_cm).all()  # mm both ways
    assert (t.no_foothold == laz_blocks.no_foothold).all()


def test_cloud_without_a_crs_or_with_a_bad_line_is_refused(tmp_path):
    pts = river_bank_points()[:100]
    _write_ply(tmp_path / "nocrs.ply", pts)
    with pytest.raises(SurveyError, match="no CRS"):
        import_survey(tmp_path / "nocrs.ply")
    (tmp_path / "bad.xyz").write_text("400011.0 5000021.0 101.0\n400011.1 5000021.0 x1\n")
    _crs_sidecar(tmp_path / "bad.xyz")
    with pytest.raises(SurveyError, match="not x, y, z numbers"):
        import_survey(tmp_path / "bad.xyz")
    (tmp_path / "junk.ply").write_bytes(b"ply\nformat nonsense\n")
    _crs_sidecar(tmp_path / "junk.ply")
    with pytest.raises(SurveyError, match="not a readable PLY"):
        import_survey(tmp_path / "junk.ply")
