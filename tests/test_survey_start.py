"""The start on uneven ground (PTINTO.md section 9): on a survey each rest footprint
stands on its own Floor, the body level the rest height above their mean; the baseline and
the optimiser plan from it and the checker certifies it; a posture outside Table I is one
error line naming the six heights; a block grid keeps section 3's rule."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ptinto_opt.cli import main
from ptinto_opt.errors import StartError
from ptinto_opt.planners.baseline import walk_stepwise
from ptinto_opt.robot.frames import rot_z, to_local
from ptinto_opt.robot.geometry import PTINTO, admissible, angles_from_feet_local
from ptinto_opt.statics.start import start_fault, start_pose
from ptinto_opt.terrain.grid import MapFrame, Terrain
from ptinto_opt.terrain.survey import write_import
from ptinto_opt.verify.checker import check_trajectory

START = (3.1, 2.5)  # [m] the rest footprints lie inside blocks (7,6) (6,7) (4,6) (4,3)
FOOT_BLOCKS = ((7, 6), (6, 7), (4, 6), (4, 3), (6, 2), (7, 3))  # (6,2) (7,3), legs 1-6
UNEVEN_CM = (3, 5, 0, 2, 4, 1)
FRAME = MapFrame("EPSG:32633", (400000.0, 5000000.0), 100.0)


def _ground(under_feet_cm=UNEVEN_CM, survey: bool = True) -> Terrain:
    h = np.zeros((16, 10), dtype=int)
    for (i, j), z in zip(FOOT_BLOCKS, under_feet_cm, strict=True):
        h[i, j] = z
    if survey:
        return Terrain(h, "uneven", None, math.nan, np.zeros(h.shape, bool), False, FRAME)
    return Terrain(h, "uneven", START, 6.0)


def test_start_pose_stands_each_foot_on_its_floor():
    t = _ground()
    pose = start_pose(t, START)
    assert np.allclose(pose.feet[:, 2], np.array(UNEVEN_CM) / 100.0, atol=1e-12)
    assert pose.body_pos[2] == pytest.approx(np.mean(UNEVEN_CM) / 100 + PTINTO.body_height)
    assert np.array_equal(pose.body_rot, rot_z(0.0))
    local = to_local(pose.body_pos, pose.body_rot, pose.feet)
    assert np.allclose(angles_from_feet_local(local), pose.angles, atol=1e-12)
    assert admissible(pose.angles).all()
    assert not np.allclose(pose.angles, np.asarray(PTINTO.rest_angles))  # not the rest pose
    assert start_fault(pose.body_pos, pose.body_rot, pose.angles, pose.feet,
                       np.ones(6, bool), t) is None
    lifted = pose.body_pos + [0.0, 0.0, 0.01]  # 1 cm above the rest height
    assert "off its height" in start_fault(lifted, pose.body_rot, pose.angles, pose.feet,
                                           np.ones(6, bool), t)


def test_level_survey_start_is_the_rest_pose():
    pose = start_pose(_ground((2,) * 6), START)
    assert np.array_equal(pose.angles, np.tile(PTINTO.rest_angles, (6, 1)))
    assert pose.floor_z == 0.02 and np.allclose(pose.feet[:, 2], 0.02, atol=1e-12)


def test_block_grid_keeps_the_rest_pose_rule():
    with pytest.raises(StartError, match="is not flat"):
        start_pose(_ground(survey=False), START)


def test_baseline_plans_from_uneven_ground_and_is_certified():
    t = _ground()
    run = walk_stepwise(t, start_xy=START, goal_x=4.0, max_paces=2, lift=0.25)
    traj = run.trajectory
    assert np.allclose(traj.feet_world[0, :, 2], np.array(UNEVEN_CM) / 100.0)
    assert traj.body_pos[-1, 0] > START[0] + 0.1  # it walked
    report = check_trajectory(traj, t)
    assert report.ok, report


@pytest.mark.slow
def test_optimiser_plans_a_pace_from_uneven_ground_and_is_certified():
    from ptinto_opt.planners.optimiser import plan

    t = _ground()
    run = plan(t, start_xy=START, goal_x=6.0, max_paces=1)
    traj = run.trajectory
    assert run.paces == 1 and len(traj) > 10
    assert np.allclose(traj.feet_world[0, :, 2], np.array(UNEVEN_CM) / 100.0)
    assert traj.body_pos[-1, 0] > START[0] + 0.1
    report = check_trajectory(traj, t)
    assert report.ok, report


def test_inadmissible_start_is_one_error_line_naming_the_six_heights(tmp_path, capsys):
    heights = (3, 5, 0, 2, 4, 60)  # leg 6 on a 60 cm block: its knee leaves Table I
    t = _ground(heights)
    with pytest.raises(StartError, match="not admissible"):
        start_pose(t, START)
    write_import(t, tmp_path / "blocks")
    e, n = FRAME.to_map(*START)
    code = main(["baseline", "--terrain", str(tmp_path / "blocks"), "--start-map",
                 f"{float(e)},{float(n)}", "--goal-map", "400004,5000002.5",
                 "--out", str(tmp_path / "run"), "--quiet"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1, err
    assert "heights 3, 5, 0, 2, 4, 60 cm" in err[0] and "leg 6 leaves Table I" in err[0]
    assert not (tmp_path / "run").exists()



def _narrow(spread_deg: float):
    """PTinto with its corner legs' edges ``spread_deg`` [deg] from the middle legs':
    the rest footprints' hull is 2 x 116.5 sin(spread) cm long, so the stance keeps less
    than 5 cm of margin ahead and behind the body centre below about 2.5 deg."""
    from dataclasses import replace

    az = (90.0 - spread_deg, 90.0, 90.0 + spread_deg,
          -90.0 - spread_deg, -90.0, -90.0 + spread_deg)
    return replace(PTINTO, edge_azimuths=tuple(math.radians(a) for a in az))


def _ground_under(geo, under_feet_cm) -> Terrain:
    """A 16 x 10 survey of zero blocks with the blocks under ``geo``'s rest footprints
    about START raised to ``under_feet_cm`` (legs 1-6; the narrow stance's left legs
    share a block, and so do its right legs)."""
    from ptinto_opt.terrain.ground import rest_feet_world

    h = np.zeros((16, 10), dtype=int)
    for (x, y, _), z in zip(rest_feet_world(START, 0.0, geo), under_feet_cm, strict=True):
        h[int(x // 0.5), int(y // 0.5)] = z
    return Terrain(h, "uneven", None, math.nan, np.zeros(h.shape, bool), False, FRAME)


@pytest.mark.parametrize("under_feet_cm", [(4, 4, 4, 1, 1, 1), (2,) * 6])
def test_start_without_a_5_cm_margin_is_refused_naming_the_six_heights(under_feet_cm):
    narrow, wide = _narrow(2.0), _narrow(10.0)  # margins about 4 cm and 20 cm
    t = _ground_under(narrow, under_feet_cm)
    with pytest.raises(StartError) as refused:
        start_pose(t, START, narrow)
    said = str(refused.value)
    heights = ", ".join(str(z) for z in under_feet_cm)
    assert "\n" not in said and said.startswith("uneven: start (3.1 m, 2.5 m): ")
    assert f"stand on heights {heights} cm" in said
    margin_cm = float(said.split("its stability margin ")[1].split(" cm")[0])
    assert 3.0 < margin_cm < 5.0 and said.endswith("is below 5 cm")
    with pytest.raises(StartError, match="stability margin"):
        walk_stepwise(t, start_xy=START, goal_x=4.0, max_paces=1, geo=narrow)
    pose = start_pose(_ground_under(wide, under_feet_cm), START, wide)  # the same heights
    assert np.allclose(pose.feet[:, 2], np.array(under_feet_cm) / 100.0, atol=1e-12)
    assert admissible(pose.angles, wide).all()
