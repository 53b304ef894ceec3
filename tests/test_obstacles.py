"""Obstacle boxes in the pace NLP: the tibia clearance is sound and smooth, the boxes are the
tall blocks a tibia can reach, and a pace solved with them keeps its tibias out of blocks."""

from __future__ import annotations

from dataclasses import replace

import casadi as ca
import numpy as np
import pytest

from ptinto_opt.planners.optimiser.candidates import LandingChooser
from ptinto_opt.planners.optimiser.densify import Knot
from ptinto_opt.planners.optimiser.formulation import pace_problems
from ptinto_opt.planners.optimiser.legik import LegInverse
from ptinto_opt.planners.optimiser.obstacles import segment_box_clearance
from ptinto_opt.planners.optimiser.pace import PacePlanner
from ptinto_opt.planners.optimiser.params import Formulation, Limits, PaceParams, PlannerParams
from ptinto_opt.planners.optimiser.sections import StageContext
from ptinto_opt.planners.optimiser.setting import Landing, PaceSetting
from ptinto_opt.planners.optimiser.solvers import InteriorPoint, NLPBuilder
from ptinto_opt.planners.optimiser.symbolic import SymbolicKinematics
from ptinto_opt.robot.geometry import PTINTO, TRIPODS, leg_points_local
from ptinto_opt.terrain.ground import load_terrain, rest_feet_world
from ptinto_opt.verify.solids import intrusions, leg_points_world

SHARP = Formulation().solid_sharpness


def _clearance():
    a, b, box = ca.SX.sym("a", 3), ca.SX.sym("b", 3), ca.SX.sym("box", 6)
    return ca.Function("c", [a, b, box], [segment_box_clearance(a, b, box, SHARP)])


def _inside(a, b, box, n=2001) -> bool:
    p = a + np.linspace(0.0, 1.0, n)[:, None] * (b - a)
    return bool((np.abs(p - box[:3]) < box[3:]).all(axis=1).any())


@pytest.mark.slow
def test_a_positive_clearance_keeps_the_whole_segment_out_of_its_box():
    f = _clearance()
    rng = np.random.default_rng(7)
    positive = 0
    for _ in range(3000):
        box = np.r_[rng.uniform(-1, 1, 3), rng.uniform(0.05, 1.0, 3)]
        a = rng.uniform(-2, 2, 3)
        u = rng.normal(size=3)
        b = a + 1.4 * u / np.linalg.norm(u)
        c = float(f(a, b, box))
        if c > 0:
            positive += 1
            assert not _inside(a, b, box)
            # and by at least c: moved by less towards the box along any axis, still out
            for axis in np.eye(3):
                for sign in (-1.0, 1.0):
                    shift = 0.999 * c * sign * axis
                    assert not _inside(a + shift, b + shift, box)
    assert positive > 500


def test_the_clearance_of_a_tibia_beside_a_face_is_its_distance_less_the_smoothing():
    f = _clearance()
    box = np.array([0.5, 0.0, -0.35, 0.5, 1.0, 0.65])  # x in [0, 1], top 0.3
    for gap in (0.02, 0.05, 0.1):
        a = np.array([-gap, 0.0, 0.02])
        c = float(f(a, a + [0.0, 0.0, 1.41], box))
        assert gap - np.log(6) / SHARP - 2e-3 <= c <= gap - np.log(6) / SHARP + 1e-3
    # Leaning over the block's edge: inside, so negative.
    a = np.array([-0.05, 0.0, 0.02])
    assert float(f(a, a + 1.41 * np.array([np.sin(0.35), 0, np.cos(0.35)]), box)) < 0


def test_the_clearance_jacobian_matches_finite_differences():
    kin = SymbolicKinematics()
    ik = LegInverse(kin.robot)
    ctx = StageContext(NLPBuilder(), kin, ik, 1, obstacle_slots=2, sharpness=SHARP)
    body = np.array([1.0, 2.5, 1.12])
    feet = rest_feet_world((1.0, 2.5), 0.0).T + np.array([[0.05], [0.0], [0.0]])
    # Slot 0: a 30 cm block 4 cm ahead of leg 6's foot; slot 1: one beside leg 2's.
    obstacles = np.r_[np.eye(6)[5], np.eye(6)[1],
                      feet[0, 5] + 0.29, feet[1, 5], -0.35, 0.25, 0.3, 0.65,
                      feet[0, 1], feet[1, 1] - 0.3, -0.35, 0.3, 0.25, 0.65]
    x = ca.SX.sym("x", 3 + 2 + 18)
    out = ctx.clearance_function(x[:3], x[3:5], ca.reshape(x[5:], 3, 6), obstacles)
    fn = ca.Function("j", [x], [out, ca.jacobian(out, x)])
    x0 = np.r_[body, 0.02, -0.03, feet.T.ravel()]  # feet leg-major, as reshape reads them
    value, jac = (np.array(v) for v in fn(x0))
    assert np.all(np.abs(value) < 0.1)  # near the boxes: where the constraint bites
    h = 1e-6
    fd = np.column_stack([(np.array(fn(x0 + h * e)[0]) - np.array(fn(x0 - h * e)[0])).ravel()
                          / (2 * h) for e in np.eye(len(x0))])
    np.testing.assert_allclose(jac, fd, atol=1e-6)
    assert np.abs(jac).max() > 0.1


def _chooser(name: str) -> LandingChooser:
    return LandingChooser(load_terrain(name), PaceParams(), Limits(), Formulation().obstacle_slots)


def test_the_obstacles_are_the_tall_blocks_a_tibia_can_reach():
    # The rest pose with the front feet 5 cm before a 30 cm step (x = 3.0 m).
    reach = PTINTO.edge_radius + PTINTO.femur * np.sin(np.radians(75))
    body_x = 3.0 - 0.05 - reach * np.cos(PTINTO.edge_azimuths[0])
    feet = rest_feet_world((body_x, 2.5), 0.0)
    stance = np.array([j for j in range(6) if j not in TRIPODS[0]])
    landings = [Landing((0, 0), (f[0] + 0.1, f[0] + 0.3, f[1] - 0.1, f[1] + 0.1), 0.0, 0.02)
                for f in feet[list(TRIPODS[0])]]
    got = _chooser("step-up:30").obstacles(feet, TRIPODS[0], landings)
    legs = sorted(o.leg for o in got)
    assert legs == [0, 5]  # the front legs: stance leg 6 and swing leg 1
    for o in got:
        assert o.box[0] == pytest.approx(3.0) and o.top == pytest.approx(0.3)
        assert o.box[1] < 6.5  # the step runs on to x = 10 m: clipped 3 m from the feet
        assert o.bottom < feet[o.leg, 2] - 0.5
    assert set(stance) & set(legs) == {5}
    # No block rises more than obstacle_rise (20 cm) above paper's feet: no box at all.
    paper = _chooser("paper")
    for x in np.arange(1.0, 6.0, 0.25):
        for z in (0.0, 0.05, 0.1):
            f = rest_feet_world((x, 2.5), z)
            assert paper.obstacles(f, TRIPODS[0], landings) == ()
    assert _chooser("flat").obstacles(feet, TRIPODS[0], landings) == ()


# The start of step-up:30's fourth pace planned without obstacle boxes: leg 1 on the step,
# leg 6 5 cm before it; legs 2, 4 and 6 swing to the floor before the step.
PACE4 = Knot(np.array([2.369825, 2.296164, 1.161186]), -0.012330, -0.032720, np.array([
    [3.628683, 3.332555, 0.3], [2.094731, 3.316750, 0.0], [1.906863, 2.926015, 0.0],
    [1.277729, 1.505720, 0.0], [2.710390, 1.197393, 0.0], [2.949997, 1.504401, 0.0]]))


@pytest.mark.slow
def test_a_pace_next_to_a_tall_block_keeps_its_tibias_out_where_the_plain_nlp_does_not():
    terrain = load_terrain("step-up:30")
    params = PlannerParams()
    planner = PacePlanner(terrain, params)
    swing = TRIPODS[1]
    floor = (-999.95, 2.95, -999.95, 999.95)  # the floor's flat top before the step
    landings = [Landing(b, floor, 0.0, 0.02) for b in ((4, 6), (3, 3), (5, 3))]
    boxes = planner.chooser.obstacles(PACE4.feet, swing, landings)
    assert boxes and all(o.top == pytest.approx(0.3) for o in boxes)
    s = PaceSetting(PACE4, swing, tuple(landings), np.array([0.02, 0.02, 0.3]),
                    params.pace.w_mid_rough, params.limits.angle_margin, params.limits,
                    params.pace.guess_advance, obstacles=boxes)
    depth = {}
    for solid in (False, True):
        pp = pace_problems(replace(params.formulation, solid=solid))[swing]
        setting = s if solid else replace(s, obstacles=())
        pp.configure(setting)
        pp.initial_guess(setting)
        sol = InteriorPoint().solve(pp.problem)
        rows, _ = planner.densify(4, pp, sol, setting)
        legs = leg_points_world(rows.body_pos, rows.body_rot, leg_points_local(rows.angles))
        depth[solid] = float(intrusions(rows.body_pos, rows.body_rot, legs, terrain).legs.max())
    assert depth[False] > 0.01  # the plain NLP leans a tibia centimetres into the step
    assert depth[True] <= 0.0

