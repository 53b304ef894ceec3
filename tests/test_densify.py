"""Dense re-sampling of a solved pace: increments within Step/Deg, exact knots, one
inverse-geometry pass per pace."""

from __future__ import annotations

import numpy as np

from ptinto_opt.planners.optimiser.densify import (
    Knot,
    linear_segment,
    pace_rows,
    turn_segment,
)
from ptinto_opt.robot.frames import rotation_angle
from ptinto_opt.robot.geometry import DEG_STEP, STEP, angles_from_feet_local
from ptinto_opt.terrain.ground import rest_feet_world

BODY = np.array([1.0, 2.0, 1.14])
FEET = rest_feet_world((1.0, 2.0), 0.0)
SWING = np.array([False, True, False, True, False, True])


def test_a_linear_segment_moves_in_increments_below_one_step_and_ends_on_the_knot():
    end_feet = FEET.copy()
    end_feet[SWING, 0] += 0.5
    a = Knot(BODY, 0.05, -0.02, FEET)
    b = Knot(BODY + [0.3, 0.01, 0.02], 0.05, -0.02, end_feet)
    seg = linear_segment("progress", a, b, ~SWING)
    bodies = np.vstack([a.body, seg.bodies])
    local = np.einsum("ij,nkj->nki", a.rot.T, np.concatenate([[a.feet], seg.feet])
                      - bodies[:, None])
    assert np.linalg.norm(np.diff(bodies, axis=0), axis=1).max() <= STEP
    assert np.linalg.norm(np.diff(local, axis=0), axis=2).max() <= STEP
    np.testing.assert_array_equal(seg.feet[-1], b.feet)
    np.testing.assert_allclose(seg.bodies[-1], b.body, atol=1e-15)
    assert (seg.supp == ~SWING).all() and seg.section == "progress"


def test_a_segment_without_motion_has_no_rows():
    a = Knot(BODY, 0.0, 0.0, FEET)
    assert linear_segment("raise", a, a, ~SWING) is None
    assert turn_segment(a, a) is None
    assert len(pace_rows(3, [None, None])) == 0


def test_a_turn_rotates_in_increments_below_one_degree_to_the_end_attitude():
    a, b = Knot(BODY, 0.0, 0.0, FEET), Knot(BODY, 0.1, -0.2, FEET)
    seg = turn_segment(a, b)
    rots = np.concatenate([[a.rot], seg.rots])
    steps = [rotation_angle(r0.T @ r1) for r0, r1 in zip(rots[:-1], rots[1:], strict=True)]
    assert max(steps) <= DEG_STEP
    np.testing.assert_allclose(seg.rots[-1], b.rot, atol=1e-12)
    assert (seg.bodies == BODY).all() and (seg.feet == FEET).all()


def test_pace_rows_join_the_sections_in_order_with_their_angles():
    up = FEET.copy()
    up[SWING, 2] += 0.1
    k0, k1 = Knot(BODY, 0.0, 0.0, FEET), Knot(BODY, 0.0, 0.0, up)
    k2 = Knot(BODY, 0.05, 0.0, up)
    rows = pace_rows(4, [linear_segment("raise", k0, k1, ~SWING), turn_segment(k1, k2)])
    n_raise = int(np.sum(rows.section == "raise"))
    assert n_raise >= 10 and (rows.section[n_raise:] == "angles").all()
    assert (rows.pace == 4).all()
    local = np.einsum("nji,nkj->nki", rows.body_rot, rows.feet_world - rows.body_pos[:, None])
    np.testing.assert_allclose(rows.angles, angles_from_feet_local(local), atol=1e-12)
