"""Streamed certification: a trajectory given part by part is written and judged as the
whole of it would be."""

from __future__ import annotations

import numpy as np
import pytest

from ptinto_opt.planners.optimiser.planner import plan
from ptinto_opt.robot.trajectory import Trajectory, parse_csv_text, trajectory_csv_text
from ptinto_opt.runs.certify import StreamCertifier
from ptinto_opt.runs.metrics import pace_advances
from ptinto_opt.statics.stream import StaticsStream
from ptinto_opt.terrain.ground import load_terrain
from ptinto_opt.verify.checker import check_trajectory


@pytest.fixture(scope="module")
def paper_run():
    terrain = load_terrain("paper")
    return terrain, plan(terrain, max_paces=4).trajectory


def _broken(traj: Trajectory, rng) -> Trajectory:
    """A copy with a few rows broken in several ways (angles, feet, supports, body)."""
    t = traj.slice(0)
    t.angles = t.angles.copy()
    t.feet_world = t.feet_world.copy()
    t.supp = t.supp.copy()
    t.body_pos = t.body_pos.copy()
    n = len(t)
    for k in rng.choice(np.arange(1, n), 6, replace=False):
        t.angles[k, k % 6, 1] += 0.3
    for k in rng.choice(np.arange(1, n), 4, replace=False):
        t.feet_world[k, 2, 2] -= 0.05
    t.supp[rng.choice(np.arange(1, n), 3, replace=False), :4] = False
    t.body_pos[n // 2:, 0] += 0.02
    return t


def _streamed(traj, terrain, cuts):
    texts = []
    cert = StreamCertifier(terrain, texts.append)
    for a, b in zip(cuts[:-1], cuts[1:], strict=True):
        cert.add(traj.slice(a, b))
    return cert, "".join(texts)


@pytest.mark.parametrize("broken", [False, True])
def test_a_trajectory_streamed_in_parts_is_written_and_judged_as_the_whole(paper_run, broken):
    terrain, traj = paper_run
    rng = np.random.default_rng(5)
    if broken:
        traj = _broken(traj, rng)
    text = trajectory_csv_text(StaticsStream().add(traj, strict=False))
    whole = check_trajectory(parse_csv_text(text), terrain)
    assert whole.ok is not broken
    for _ in range(3):
        inner = np.sort(rng.choice(np.arange(1, len(traj)), 7, replace=False))
        cuts = [0, *inner.tolist(), len(traj)]
        cert, streamed = _streamed(traj, terrain, cuts)
        assert streamed == text
        got = cert.report
        assert got.problems == whole.problems
        assert (got.min_margin_m, got.margin_row, got.rows) == (
            whole.min_margin_m, whole.margin_row, whole.rows)
        np.testing.assert_allclose(cert.pace_advances(), pace_advances(traj), atol=1e-9)
        assert cert.distance_m == pytest.approx(traj.body_pos[-1, 0] - traj.body_pos[0, 0],
                                                abs=1e-9)


def test_nothing_streamed_is_no_states():
    cert = StreamCertifier(load_terrain("flat"), lambda text: None)
    assert not cert.report.ok and cert.rows == 0


def test_a_streamed_export_writes_what_the_whole_export_writes(paper_run, tmp_path):
    from ptinto_opt.runs.export import certify_and_export, stream_and_export

    terrain, _ = paper_run
    whole = certify_and_export(plan(terrain, max_paces=4), terrain, tmp_path / "whole")
    streamed = stream_and_export(lambda sink: plan(terrain, max_paces=4, sink=sink), terrain,
                                 tmp_path / "streamed")
    assert ((tmp_path / "whole" / "trajectory.csv").read_bytes()
            == (tmp_path / "streamed" / "trajectory.csv").read_bytes())
    timing = {"wall_time_s", "median_pace_time_s", "files", "build_time_s", "statics_time_s"}
    assert {k: v for k, v in whole.items() if k not in timing} == {
        k: v for k, v in streamed.items() if k not in timing}
    assert streamed["status"] == "paces_exhausted" and streamed["rows"] > 100


def test_a_streamed_run_that_breaks_an_invariant_is_kept_as_rejected(paper_run, tmp_path):
    from ptinto_opt.runs.export import stream_and_export
    from ptinto_opt.runs.result import RunResult

    terrain, traj = paper_run
    broken = _broken(traj, np.random.default_rng(1))

    def run(sink):
        for a in range(0, len(broken), 100):
            sink(broken.slice(a, a + 100))
        return RunResult("optimised", "paper", "reached", "made up", 4, broken.slice(-1), 0.1)

    record = stream_and_export(run, terrain, tmp_path / "out")
    assert record["status"] == "check_failed" and record["planner_status"] == "reached"
    assert (tmp_path / "out" / "trajectory_rejected.csv").exists()
    assert not (tmp_path / "out" / "trajectory.csv").exists()
    assert record["rows"] == len(broken) and record["checker_problems"]
