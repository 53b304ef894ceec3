"""The picture commands of the CLI write real, decodable images."""

import csv
import json

import numpy as np
import pytest
from PIL import Image

from ptinto_opt.cli import main


def _colours(rgb: np.ndarray) -> int:
    """How many distinct colours an (H, W, 3) uint8 image has (one 24-bit code each)."""
    codes = rgb.reshape(-1, 3).astype(np.uint32) @ np.array([1 << 16, 1 << 8, 1], np.uint32)
    return len(np.unique(codes))


def _assert_picture(path, min_size=(300, 200)):
    assert path.is_file() and path.stat().st_size > 1000
    with Image.open(path) as im:
        assert im.size[0] >= min_size[0] and im.size[1] >= min_size[1]
        pixels = np.asarray(im.convert("RGB"))
    assert pixels.std() > 5  # not a blank page
    assert _colours(pixels) > 20


@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("run")
    assert main(["baseline", "--terrain", "flat", "--paces", "2", "--lift-cm", "25",
                 "--out", str(out), "--quiet"]) == 0
    return out / "trajectory.csv"


def test_view_draws_a_chosen_pace(short_run, tmp_path):
    out = tmp_path / "view.png"
    assert main(["view", str(short_run), "--terrain", "flat", "--out", str(out),
                 "--pace", "2"]) == 0
    _assert_picture(out)


def test_view_rejects_a_row_outside_the_run(short_run, tmp_path, capsys):
    out = tmp_path / "view.png"
    assert main(["view", str(short_run), "--terrain", "flat", "--out", str(out),
                 "--row", "100000"]) == 2
    assert capsys.readouterr().err.startswith("ptinto-opt: error:")
    assert not out.exists()


def test_animate_writes_a_gif_with_many_frames(short_run, tmp_path):
    out = tmp_path / "walk.gif"
    assert main(["animate", str(short_run), "--terrain", "flat", "--out", str(out),
                 "--max-frames", "12", "--quiet"]) == 0
    with Image.open(out) as im:
        assert im.n_frames > 1
        first = np.asarray(im.convert("RGB"))
        im.seek(im.n_frames - 1)
        assert not np.array_equal(first, np.asarray(im.convert("RGB")))  # frames differ
    _assert_picture(out)


@pytest.mark.slow
def test_compare_writes_three_runs_a_table_and_plots(tmp_path, capsys):
    out = tmp_path / "cmp"
    assert main(["compare", "--terrain", "flat", "--paces", "2", "--out", str(out),
                 "--quiet"]) == 0
    printed = capsys.readouterr().out
    assert "optimised" in printed and "baseline_lift25" in printed
    for method in ("optimised", "baseline", "baseline_lift25"):
        assert (out / method / "trajectory.csv").is_file()
        _assert_picture(out / method / "forces.png")
    assert (out / "compare_forces.png").is_file()
    with open(out / "comparison.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert [r["method"] for r in rows] == ["optimised", "baseline", "baseline_lift25"]
    for key in ("mean_stride_m", "best_stride_m", "min_margin_m", "mean_angle_offset_deg",
                "actuator_travel_m", "wall_time_s", "time_per_m_s", "actuator_work_J",
                "cost_of_transport", "peak_hip_force_N", "peak_knee_force_N",
                "peak_a1_torque_Nm"):
        assert all(r[key] != "" for r in rows)
    for r in rows:  # section 8's figures are the runs' own
        summary = json.loads((out / r["method"] / "summary.json").read_text())
        for key in ("actuator_work_J", "cost_of_transport", "peak_knee_force_N"):
            assert float(r[key]) == summary[key]
    assert "CoT" in printed and "peak hip N" in printed
    # two optimised paces go further than two paces of the paper's method
    dist = {r["method"]: float(r["distance_m"]) for r in rows}
    assert dist["optimised"] > dist["baseline_lift25"] > dist["baseline"]
    pngs = sorted(out.glob("*.png"))
    assert len(pngs) >= 4
    for p in pngs:
        _assert_picture(p)
