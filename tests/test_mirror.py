"""The time-reversal mirror: an involution, and a climbed step mirrored is a valid descent."""

from __future__ import annotations

import numpy as np
import pytest

from ptinto_opt import check_trajectory, load_terrain, plan
from ptinto_opt.robot.frames import axis_angle_rot
from ptinto_opt.robot.trajectory import Trajectory
from ptinto_opt.verify.mirror import LEG_MIRROR, reverse_and_mirror

FIELDS = ("pace", "section", "body_pos", "body_rot", "angles", "feet_world", "supp",
          "hip_act", "knee_act", "quat_norm")


def _tiny() -> Trajectory:
    """Five arbitrary states (not a walk): every field distinct per row and leg."""
    rng = np.random.default_rng(4)
    n = 5
    rot = axis_angle_rot(np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8]),
                         rng.uniform(-0.2, 0.2, n))
    return Trajectory(
        pace=np.array([1, 1, 2, 2, 3]),
        section=np.array(["raise", "progress", "lower", "angles", "height"], dtype=object),
        body_pos=rng.uniform(0, 7, (n, 3)), body_rot=rot,
        angles=rng.uniform(-0.5, 1.5, (n, 6, 3)), feet_world=rng.uniform(0, 7, (n, 6, 3)),
        supp=rng.random((n, 6)) < 0.5, hip_act=rng.random((n, 6)),
        knee_act=rng.random((n, 6)), quat_norm=1 + 1e-3 * rng.random(n))


def test_the_mirror_is_an_involution():
    traj, terrain = _tiny(), load_terrain("random:5:16x10:30")
    image, mirrored = reverse_and_mirror(traj, terrain)
    back, grid = reverse_and_mirror(image, mirrored)
    np.testing.assert_array_equal(grid.heights_cm, terrain.heights_cm)
    for name in FIELDS:
        a, b = getattr(back, name), getattr(traj, name)
        if a.dtype.kind in "fc":
            np.testing.assert_allclose(a, b, rtol=0, atol=1e-12, err_msg=name)
        else:
            np.testing.assert_array_equal(a, b, err_msg=name)
    # Not the identity: time, x, legs and A1 did change.
    assert image.pace.tolist() == [1, 2, 2, 3, 3]
    assert image.body_pos[0, 0] == pytest.approx(8.0 - traj.body_pos[-1, 0], abs=1e-12)
    assert image.angles[0, 0, 0] == pytest.approx(-traj.angles[-1, LEG_MIRROR[0], 0])
    assert np.allclose(np.linalg.det(image.body_rot), 1.0)


def test_a_climbed_step_up_mirrored_is_a_valid_descent():
    terrain = load_terrain("step-up:20")
    result = plan(terrain)
    assert result.status == "reached", result.reason
    image, mirrored = reverse_and_mirror(result.trajectory, terrain)
    report = check_trajectory(image, mirrored, check_start=False)
    assert report.ok, report.violations
    assert report.min_margin_m > 0
    # The 20-row grid mirrored about x = 5 m puts the edge at x = 7 m (rows 0-13 at 20 cm),
    # not at step-down:20's x = 3 m: the same step, 4 m further on.
    np.testing.assert_array_equal(mirrored.heights_cm, terrain.heights_cm[::-1])
    assert (mirrored.heights_cm[:14] == 20).all() and (mirrored.heights_cm[14:] == 0).all()
    assert not np.array_equal(mirrored.heights_cm, load_terrain("step-down:20").heights_cm)
    # The image walks forwards off the plateau to the far end.
    assert image.body_pos[0, 0] < 3.0 and image.body_pos[-1, 0] == pytest.approx(9.0)
    # Its supported feet stand on the plateau first and on the floor at the end.
    np.testing.assert_allclose(image.feet_world[0, image.supp[0], 2], 0.2, atol=1e-4)
    np.testing.assert_allclose(image.feet_world[-1, image.supp[-1], 2], 0.0, atol=1e-4)


def test_the_mirror_witness_benchmark_writes_a_valid_descent_per_climb(tmp_path):
    from benchmarks import mirror_witness

    out = tmp_path / "witness.md"
    assert mirror_witness.main(["--values", "10", "--out", str(out)]) == 0
    text = out.read_text()
    assert "| 10 | reached |" in text and "| yes |" in text
    assert "Descents witnessed: every step of 10-10 cm." in text
