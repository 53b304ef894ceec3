"""Invariant 8 (nothing passes through a block) on hand-built states and on plans."""

from __future__ import annotations

import numpy as np
import pytest

from ptinto_opt.robot.frames import to_world
from ptinto_opt.robot.geometry import (
    PTINTO,
    angles_from_feet_local,
    feet_local,
    leg_points_local,
    rest_angles,
)
from ptinto_opt.robot.trajectory import State, Trajectory
from ptinto_opt.terrain.ground import Terrain, load_terrain
from ptinto_opt.verify.checker import check_trajectory
from ptinto_opt.verify.solids import FOOT_END, segment_depths

START = np.array([1.25, 2.86, PTINTO.body_height])  # leg 2's foot 2.5 cm beyond y = 4.0


def lowering(rows: int, start=START) -> Trajectory:
    """Rest, then the body lowered 1 cm per row on its six fixed feet (valid elsewhere)."""
    feet = start + feet_local(rest_angles())
    out = []
    for k in range(rows):
        pos = start - [0, 0, 0.01 * k]
        out.append(State(1, "height", pos, np.eye(3), angles_from_feet_local(feet - pos),
                         feet, np.ones(6, bool)))
    return Trajectory.from_states(out)


def terrain_with(i: int, j: int, cm: int) -> Terrain:
    h = np.zeros((14, 10), dtype=int)
    h[i, j] = cm
    return Terrain(h, "one block", (START[0], START[1]), 6.0)


def oracle_tibia_depth(traj: Trajectory, terrain: Terrain, leg: int) -> np.ndarray:
    """The deepest of 0.1 mm samples of a tibia (without its end at F) inside a block."""
    p = leg_points_local(traj.angles)
    knee = to_world(traj.body_pos, traj.body_rot, p.knee)[:, leg]
    foot = to_world(traj.body_pos, traj.body_rot, p.foot)[:, leg]
    s = np.linspace(FOOT_END, PTINTO.tibia, 14101)[None, :, None] / PTINTO.tibia
    q = foot[:, None] + s * (knee - foot)[:, None]
    x, y = q[..., 0] / 0.5, q[..., 1] / 0.5
    inside = ((np.abs(x - np.floor(x) - 0.5) < 0.5 - 2e-3)
              & (np.abs(y - np.floor(y) - 0.5) < 0.5 - 2e-3))
    depth = np.where(inside, terrain.height_at(q[..., 0], q[..., 1]) - q[..., 2], -np.inf)
    return depth.max(axis=1)


def test_a_tibia_leaning_into_a_block_face_is_flagged_at_its_first_row():
    # Leg 2's foot stands 2.5 cm outside a 60 cm block; lowering the body leans its tibia
    # in towards the body, into the block's face.
    traj, terrain = lowering(18), terrain_with(2, 7, 60)  # 18 rows: A2, A3 in range
    oracle = oracle_tibia_depth(traj, terrain, 1)
    first = int(np.argmax(oracle > 1e-3))
    assert 0 < first < 18 and oracle[first] > 2e-3 and oracle[first - 1] < 0  # not a graze
    report = check_trajectory(traj, terrain)
    assert [(v.invariant, v.kind, v.first_row) for v in report.violations] == [(8, 0, first)]
    v = report.violations[0]
    assert v.count == 18 - first
    assert "leg 2 tibia" in v.detail and "block (2, 7) (top 60 cm)" in v.detail
    assert float(v.detail.split()[3]) == pytest.approx(100 * oracle[first], abs=0.01)


def test_the_body_sunk_into_a_tall_block_is_flagged_at_its_first_row():
    # A 90 cm block under the body only: its bottom (94.26 cm at rest) sinks 1 cm per row.
    traj = lowering(8)
    report = check_trajectory(traj, terrain_with(2, 5, 90))
    assert [(v.invariant, v.kind, v.first_row, v.count) for v in report.violations] == [
        (8, 1, 5, 3)]
    assert "the body prism 0.74 cm deep in block (2, 5) (top 90 cm)" in report.violations[0].detail


def test_segment_depths_at_a_top_and_a_side_are_within_the_tolerance():
    a, b = np.array([[0.2, 0.2, 0.3]]), np.array([[0.3, 0.3, 0.05]])
    # Ending 5 cm above the floor of a 10 cm block: 5 cm deep; at a 5 cm top: clear.
    assert segment_depths(a, b, terrain_with(0, 0, 10))[0][0] == pytest.approx(0.05)
    assert segment_depths(a, b, terrain_with(0, 0, 5))[0][0] == -np.inf
    # Down a block's side 0.5 mm inside it: on the face, within the tolerance; 2 mm: inside.
    for x, depth in [(0.4995, -np.inf), (0.498, 0.1)]:
        side = np.array([[x, 0.2, 0.3]]), np.array([[x, 0.2, 0.0]])
        assert segment_depths(*side, terrain_with(0, 0, 10))[0][0] == pytest.approx(depth)


@pytest.mark.parametrize("name", ["flat", "paper"])
def test_planned_trajectories_pass_invariant_8(name, plans):
    terrain = load_terrain(name)
    report = check_trajectory(plans(name).trajectory, terrain)
    assert report.ok, report.problems
