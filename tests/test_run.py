"""Certified export: what is written is what was checked, and only one outcome remains."""

from dataclasses import replace

import numpy as np

from ptinto_opt.planners.baseline import walk_stepwise
from ptinto_opt.robot.trajectory import read_csv
from ptinto_opt.runs.export import certify_and_export
from ptinto_opt.terrain.ground import load_terrain
from ptinto_opt.verify.checker import check_trajectory


def test_a_passing_run_is_exported_and_a_failing_one_replaces_it_as_rejected(tmp_path):
    terrain = load_terrain("flat")
    result = walk_stepwise(terrain, max_paces=1, lift=0.25)
    record = certify_and_export(result, terrain, tmp_path)
    assert record["status"] == "reached" or record["status"] == "paces_exhausted"
    assert record["files"] == [str(tmp_path / "trajectory.csv"), str(tmp_path / "summary.json")]
    assert check_trajectory(read_csv(tmp_path / "trajectory.csv"), terrain).ok

    traj = result.trajectory
    feet = traj.feet_world.copy()
    feet[5, 1, 2] -= 0.05  # leg 2 (stance in pace 1) sunk 5 cm into the floor
    broken = replace(result, trajectory=replace(traj, feet_world=feet))
    record = certify_and_export(broken, terrain, tmp_path)
    assert record["status"] == "check_failed"
    assert record["planner_status"] == result.status
    assert any("invariant 4" in p for p in record["checker_problems"])
    assert not (tmp_path / "trajectory.csv").exists()  # no stale success beside it
    assert (tmp_path / "trajectory_rejected.csv").is_file()


def test_the_exported_file_checks_like_the_states_in_memory_at_a_block_edge(tmp_path):
    terrain = load_terrain("flat")
    result = walk_stepwise(terrain, max_paces=1)
    record = certify_and_export(result, terrain, tmp_path)
    written = read_csv(tmp_path / "trajectory.csv")
    np.testing.assert_allclose(written.feet_world, result.trajectory.feet_world, atol=1e-10)
    assert record["checker_ok"] == check_trajectory(written, terrain).ok
