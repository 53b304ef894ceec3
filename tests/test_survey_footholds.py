"""Blocks without a foothold (``37!``, PTINTO.md section 9) and the ground outside a survey:
the terrain file, landings, the checker, routes and pictures."""

from __future__ import annotations

import json

import numpy as np
import pytest

from ptinto_opt.errors import GoalError, StartError
from ptinto_opt.navigation.routes.lattice import build_lattice
from ptinto_opt.planners.baseline.walk import walk_stepwise
from ptinto_opt.planners.optimiser.candidates import LandingChooser
from ptinto_opt.planners.optimiser.params import PaceParams
from ptinto_opt.robot.geometry import PTINTO, feet_local, rest_angles
from ptinto_opt.runs.export import certified_summary
from ptinto_opt.terrain.ground import (
    Terrain,
    check_start,
    line_goal,
    load_terrain,
    read_terrain_csv,
    terrain_csv_text,
)


def _marked(tmp_path, rows: list[str], json_beside: bool = False):
    path = tmp_path / "terrain.csv"
    path.write_text("\n".join(rows) + "\n")
    if json_beside:
        (tmp_path / "terrain.json").write_text(json.dumps({
            "crs": "EPSG:32633", "origin_m": [500000.0, 4500000.0], "datum_m": 12.5,
            "source_sha256": "0" * 64, "max_roughness_cm": 10, "min_valid_fraction": 0.5}))
    return read_terrain_csv(path)


def test_csv_reads_and_writes_no_foothold_blocks(tmp_path):
    t = _marked(tmp_path, ["0,5!,7", "37!,0,0"])
    assert t.heights_cm.tolist() == [[0, 5, 7], [37, 0, 0]]
    assert t.no_foothold.tolist() == [[False, True, False], [True, False, False]]
    assert t.outside_is_ground and t.restricted
    assert terrain_csv_text(t) == "0,5!,7\n37!,0,0\n"
    again = _marked(tmp_path, terrain_csv_text(t).splitlines())
    assert np.array_equal(again.no_foothold, t.no_foothold)


def test_plain_terrains_are_unrestricted():
    for spec in ("paper", "flat", "random:3"):
        t = load_terrain(spec)
        assert not t.restricted and t.no_foothold is None
        assert not t.off_foothold(np.array([[-5.0, -5.0], [1.0, 1.0]])).any()
    assert terrain_csv_text(load_terrain("paper")).splitlines()[6] == "10,10,10,5,5,5,5,5,5,5"


def test_terrain_json_beside_makes_a_survey(tmp_path):
    t = _marked(tmp_path, ["0"] * 12, json_beside=False)
    assert t.start_xy is not None
    rows = [",".join(["0"] * 12)] * 12
    s = _marked(tmp_path, rows, json_beside=True)
    assert not s.outside_is_ground and s.start_xy is None
    assert s.georef.origin_m == (500000.0, 4500000.0) and s.georef.datum_m == 12.5
    with pytest.raises(StartError, match="no start given"):
        check_start(s, s.start_xy)
    with pytest.raises(GoalError, match="no default goal"):
        line_goal(s, (3.0, 3.0))
    # Near the edge the rest footprints fall outside the survey.
    with pytest.raises(StartError, match="outside the survey"):
        check_start(s, (0.8, 3.0))
    assert check_start(s, (3.0, 3.0)) == 0.0


def test_start_on_a_no_foothold_block_is_refused(tmp_path):
    feet = feet_local(rest_angles(), PTINTO)[:, :2] + np.array([1.0, 2.5])
    i, j = (int(v) for v in np.floor(feet[1] / 0.5))  # leg 2's block
    rows = [",".join(["0"] * 10)] * 14
    rows[i] = ",".join("0!" if c == j else "0" for c in range(10))
    t = _marked(tmp_path, rows)
    assert (np.flatnonzero(t.off_foothold(feet)) + 1).tolist() == [2]
    with pytest.raises(StartError, match="legs 2 fall on blocks without a foothold"):
        check_start(t, (1.0, 2.5))


def test_baseline_landing_on_a_no_foothold_block_fails_the_checker(tmp_path):
    rows = [",".join(["0"] * 10)] * 14
    rows[5] = rows[6] = ",".join(["0!"] * 10)
    t = _marked(tmp_path, rows)
    result = walk_stepwise(t, lift=0.25)
    flat = walk_stepwise(load_terrain("flat"), lift=0.25)
    assert result.status == flat.status  # the paper's method does not look at them
    record = certified_summary(result, t)
    assert record["status"] == "check_failed"
    assert any("invariant 4" in p and "without a foothold" in p
               for p in record["checker_problems"])
    assert certified_summary(flat, load_terrain("flat"))["status"] == flat.status


def test_landing_candidates_avoid_no_foothold_blocks(tmp_path):
    rows = [",".join(["0"] * 10)] * 14
    for r in (4, 5):
        rows[r] = ",".join(["0!"] * 10)
    t = _marked(tmp_path, rows)
    chooser = LandingChooser(t, PaceParams())
    feet = np.c_[feet_local(rest_angles(), PTINTO)[:, :2] + np.array([1.9, 2.5]), np.zeros(6)]
    swing = (0, 2, 4)
    free = (feet[list(swing), :2] + np.array([0.6, 0.0])).ravel()
    seen = 0
    for cand in chooser.candidates(feet, swing, free, rough=False):
        for ld in cand:
            assert t.holds_foot(*ld.block)
            x0, x1, y0, y1 = ld.box
            corners = np.array([[x, y] for x in (x0, x1) for y in (y0, y1)])
            assert not t.off_foothold(corners).any()
        seen += 1
    assert seen > 0
    plain = LandingChooser(load_terrain("flat"), PaceParams())
    blocks = {ld.block for c in plain.candidates(feet, swing, free, False) for ld in c}
    assert any(not t.holds_foot(*b) for b in blocks)  # without marks they were chosen


def test_route_lattice_keeps_off_no_foothold_ground():
    h = np.zeros((20, 20), dtype=int)
    mask = np.zeros_like(h, dtype=bool)
    mask[8:12, 8:12] = True
    t = Terrain(h, "pond", None, float("nan"), mask, False)
    lat = build_lattice(t, (-1.0, 11.0, -1.0, 11.0), 0.25, 0.05, 0.5)
    centres = lat.origin + 0.25 * np.argwhere(lat.blocked)
    assert lat.blocked.any()
    inside_pond = ((centres >= 4.0) & (centres < 6.0)).all(axis=1)
    outside = ((centres < 0) | (centres >= 10.0)).any(axis=1)
    assert inside_pond.any() and outside.any()
    assert not lat.free[lat.cell_of(np.array([[5.0, 5.0]]))].any()
    plain = build_lattice(Terrain(h, "flat", None, float("nan")), (-1.0, 11.0, -1.0, 11.0),
                          0.25, 0.05, 0.5)
    assert not plain.blocked.any()


def test_top_view_draws_no_foothold_blocks(tmp_path):
    import matplotlib.pyplot as plt

    from ptinto_opt.viz.draw import draw_height_map, height_norm

    rows = [",".join(["0"] * 10)] * 14
    rows[5] = ",".join(["0!"] * 10)
    t = _marked(tmp_path, rows)
    fig, ax = plt.subplots()
    draw_height_map(ax, t, height_norm(t))
    hatched = [c for c in ax.collections if c.get_hatch() == "xx"]
    assert len(hatched) == 1 and len(hatched[0].get_paths()) == 10
    fig2, ax2 = plt.subplots()
    draw_height_map(ax2, load_terrain("flat"), height_norm(t))
    assert not [c for c in ax2.collections if c.get_hatch()]
    plt.close(fig)
    plt.close(fig2)
