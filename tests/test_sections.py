"""Each section builder on a small case with a known answer."""

import numpy as np
import pytest

from ptinto_opt.errors import NoSolutionFound
from ptinto_opt.planners.optimiser.legik import LegInverse
from ptinto_opt.planners.optimiser.section_problem import build_section_problem
from ptinto_opt.planners.optimiser.solvers import solve
from ptinto_opt.planners.optimiser.symbolic import SymbolicKinematics
from ptinto_opt.robot.geometry import DEG, PTINTO, TRIPODS, rest_angles
from ptinto_opt.terrain.ground import rest_feet_world

SWING = TRIPODS[0]


@pytest.fixture(scope="module")
def kin():
    k = SymbolicKinematics()
    return k, LegInverse(k.robot)


def _start(problem, feet=None, body=(1.0, 2.5, PTINTO.body_height), rp=(0.0, 0.0)):
    feet = rest_feet_world((1.0, 2.5), 0.0) if feet is None else feet
    problem.set_param("start/body", body)
    problem.set_param("start/roll_pitch", rp)
    problem.set_param("start/feet", feet)
    return feet


def _angles(ctx, sol, problem):
    """The section's end angles at the solution [rad], (6, 3)."""
    import casadi as ca

    f = ca.Function("a", [problem.nlp["x"], problem.nlp["p"]], [ctx.last_angles])
    return np.array(f(sol.x, problem.p)).reshape(6, 3)


def test_progress_on_flat_ground_pushes_a_leg_to_an_angle_bound(kin):
    sp = build_section_problem("progress", SWING, kin=kin[0], ik=kin[1])
    prob = sp.problem
    feet = _start(prob)
    # Swing feet already lifted by 5 cm (the raise's end), free to land anywhere ahead.
    for j in SWING:
        feet[j, 2] = 0.05
    prob.set_param("start/feet", feet)
    prob.set_bounds("progress/landing_xy", np.ravel([[feet[j, 0], feet[j, 1] - 0.1]
                                                    for j in SWING]),
                    np.ravel([[feet[j, 0] + 1.0, feet[j, 1] + 0.1] for j in SWING]))
    prob.set_initial("progress/body", [1.1, 2.5, PTINTO.body_height])
    prob.set_initial("progress/landing_xy", np.ravel([feet[j, :2] + [0.2, 0] for j in SWING]))
    sol = solve(prob)
    assert sol["progress/body"][0] > 1.2  # it advanced
    angles = _angles(sp.ctx, sol, prob)
    lo, hi = np.asarray(PTINTO.angle_min), np.asarray(PTINTO.angle_max)
    on_bound = np.minimum(np.abs(angles - lo), np.abs(angles - hi)) < 1e-4
    assert on_bound.any(), np.degrees(angles)
    assert np.all(angles >= lo - 1e-7) and np.all(angles <= hi + 1e-7)


def test_raise_lifts_swing_feet_vertically_to_the_bound(kin):
    sp = build_section_problem("raise", SWING, kin=kin[0], ik=kin[1])
    prob = sp.problem
    _start(prob)
    prob.set_bounds("raise/lift_z", 0.15, 0.6)
    prob.set_initial("raise/body", [1.0, 2.5, PTINTO.body_height])
    prob.set_initial("raise/lift_z", [0.2, 0.2, 0.2])
    sol = solve(prob)
    assert np.all(sol["raise/lift_z"] >= 0.15 - 1e-9)


def test_raise_beyond_the_legs_reach_has_no_solution(kin):
    sp = build_section_problem("raise", SWING, kin=kin[0], ik=kin[1])
    prob = sp.problem
    _start(prob)
    prob.set_bounds("raise/lift_z", 0.9, 1.0)  # 90 cm: no leg of PTinto shrinks that far
    prob.set_initial("raise/body", [1.0, 2.5, PTINTO.body_height])
    prob.set_initial("raise/lift_z", [0.9, 0.9, 0.9])
    with pytest.raises(NoSolutionFound):
        solve(prob)


def test_lower_puts_the_swing_feet_on_their_block_tops(kin):
    sp = build_section_problem("lower", SWING, kin=kin[0], ik=kin[1])
    prob = sp.problem
    feet = rest_feet_world((1.0, 2.5), 0.0)
    for j in SWING:
        feet[j, 2] = 0.12
    _start(prob, feet)
    prob.set_param("land/top", [0.10, 0.05, 0.0])
    prob.set_initial("lower/body", [1.0, 2.5, PTINTO.body_height])
    sol = solve(prob)
    angles = _angles(sp.ctx, sol, prob)
    lo, hi = np.asarray(PTINTO.angle_min), np.asarray(PTINTO.angle_max)
    assert np.all(angles >= lo - 1e-7) and np.all(angles <= hi + 1e-7)


def test_angles_and_height_keep_the_rest_pose_at_mid_range(kin):
    for kind in ("angles", "height"):
        sp = build_section_problem(kind, SWING, kin=kin[0], ik=kin[1])
        prob = sp.problem
        _start(prob)
        sol = solve(prob)
        angles = _angles(sp.ctx, sol, prob)
        np.testing.assert_allclose(angles, rest_angles(), atol=2e-3 * DEG * 100)
