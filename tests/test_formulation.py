"""The pace NLP: what moving or mirroring a whole pace does to its variables."""

from __future__ import annotations

from dataclasses import replace

import casadi as ca
import numpy as np
import pytest

from ptinto_opt.planners.optimiser.densify import Knot
from ptinto_opt.planners.optimiser.formulation import mirror_legs, pace_problems
from ptinto_opt.planners.optimiser.obstacles import obstacle_group, obstacle_leg_group
from ptinto_opt.planners.optimiser.params import Formulation, Limits
from ptinto_opt.planners.optimiser.setting import Landing, Obstacle, PaceSetting
from ptinto_opt.planners.optimiser.solvers import NLPBuilder
from ptinto_opt.planners.optimiser.variables import Var, points, translation_matrix
from ptinto_opt.robot.geometry import PTINTO, TRIPODS
from ptinto_opt.terrain.ground import rest_feet_world

# The plain problems and the statics variant (payload, actuator forces, the work
# objective): the same contracts hold for both.
FORMULATIONS = [Formulation(), Formulation(statics=True, objective="work"),
                Formulation(solid=True)]
PAYLOAD = (40.0, 0.1, 0.2, 0.05)  # [kg], local point [m]


@pytest.fixture(params=FORMULATIONS, ids=["plain", "statics", "solid"])
def form(request, monkeypatch):
    if request.param.statics or request.param.solid:  # interpreted: no library needed
        monkeypatch.setenv("PTINTO_OPT_COMPILE", "0")
    return request.param


def _fg(prob):
    f = ca.Function("fg", [prob.nlp["x"], prob.nlp["p"]], [prob.nlp["f"], prob.nlp["g"]])
    return lambda x, p: tuple(np.array(v).ravel() for v in f(x, p))


def _pace_point(prob, rng):
    body = np.array([1.0, 2.0, 1.14])
    prob.set_param("start/body", body)
    prob.set_param("start/roll_pitch", [0.01, -0.02])
    prob.set_param("start/feet", rest_feet_world((1.0, 2.0), 0.0))
    prob.set_param("land/top", [0.0, 0.05, 0.1])
    prob.set_param("look/lift", [0.1, 0.1, 0.1])
    prob.set_param("w/mid", 0.01)
    if "load/payload" in prob.p_groups:
        prob.set_param("load/payload", PAYLOAD)
    feet = rest_feet_world((1.0, 2.0), 0.0)
    k = 0
    while obstacle_group(k) in prob.p_groups:  # slot k: a 30 cm block beside foot k
        prob.set_param(obstacle_leg_group(k), np.eye(6)[k % 6])
        prob.set_param(obstacle_group(k), np.r_[feet[k % 6] + [0.3, 0.1, -0.35], 0.2, 0.25,
                                                 0.65])
        k += 1
    x = np.concatenate([body, [0.1, 0.1, 0.1], body + [0.2, 0, 0],
                        rest_feet_world((1.3, 2.0), 0.0)[[0, 2, 4], :2].ravel(),
                        body + [0.3, 0, 0], [0.01, 0.02], [0.0], body + [0.3, 0, 0], [0.2]])
    return x + rng.normal(0, 0.01, x.size), prob.p.copy()


def test_moving_a_pace_moves_its_variables_by_the_translation_map(form):
    rng = np.random.default_rng(3)
    problems = pace_problems(form)
    assert problems
    for pp in problems.values():
        prob = pp.problem
        fg = _fg(prob)
        x, p = _pace_point(prob, rng)
        d = np.array([0.7, -0.3, 0.2])
        prob.set_param("start/body", p[prob.p_groups["start/body"]] + d)
        prob.set_param("start/feet", p[prob.p_groups["start/feet"]].reshape(6, 3) + d)
        prob.set_param("land/top", p[prob.p_groups["land/top"]] + d[2])
        for k in range(pp.obstacle_slots):  # a box's centre moves, its half sizes do not
            box = p[prob.p_groups[obstacle_group(k)]]
            prob.set_param(obstacle_group(k), np.r_[box[:3] + d, box[3:]])
        assert pp.obstacle_slots == (form.obstacle_slots if form.solid else 0)
        np.testing.assert_allclose(prob.p, p + pp.p_translation @ d, atol=1e-15)
        f0, g0 = fg(x, p)
        f1, g1 = fg(x + pp.translation @ d, prob.p)
        np.testing.assert_allclose(f1, f0, atol=1e-9)
        np.testing.assert_allclose(g1, g0, atol=1e-9)
        # and not a map that moves nothing: the bodies do move
        assert np.allclose(pp.translation[prob.x_slice("raise/body")], np.eye(3))


def test_the_legs_mirror_in_pairs_across_the_body_axis():
    legs = mirror_legs(PTINTO.edge_azimuths)
    assert legs == (5, 4, 3, 2, 1, 0)
    assert all(legs[legs[j]] == j for j in range(6))


def test_one_tripods_pace_read_through_the_mirror_is_the_other_tripods(form):
    rng = np.random.default_rng(4)
    problems = pace_problems(form)
    a, b = problems[TRIPODS[0]], problems[TRIPODS[1]]
    x, p = _pace_point(a.problem, rng)
    mirror = b.mirror  # built with the problems, around a pace from the rest pose
    assert mirror is not None
    # At another point than the one it was checked at: same objective, constraints permuted.
    x2, p2 = x + rng.normal(0, 0.005, x.size), p + rng.normal(0, 0.005, p.size)
    f_a, g_a = _fg(a.problem)(x2, p2)
    f_b, g_b = _fg(b.problem)(mirror.x @ x2, mirror.p @ p2)
    np.testing.assert_allclose(f_b, f_a, atol=1e-9)
    np.testing.assert_allclose(g_b, g_a[mirror.g], atol=1e-9)
    # Mirrored y coordinates change sign, and so do the multipliers of their bounds.
    ys = mirror.x[b.problem.x_slice("raise/body")][1]
    assert ys[a.problem.x_slice("raise/body")][1] == -1.0
    lam = rng.normal(size=len(a.problem.lbg) + len(x))
    _, _, lam_b = mirror.solution(x2, p2, lam)
    ng = len(a.problem.lbg)
    np.testing.assert_allclose(lam_b[ng:], mirror.x @ lam[ng:])


def _mirrored(s: PaceSetting, dst_swing, legs) -> PaceSetting:
    flip = np.array([1.0, -1.0, 1.0])
    start = s.start
    feet = np.array([start.feet[legs[j]] * flip for j in range(6)])
    by_leg = dict(zip(s.swing, s.landings, strict=True))
    landings = []
    for j in dst_swing:
        ld = by_leg[legs[j]]
        x0, x1, y0, y1 = ld.box
        landings.append(Landing(ld.block, (x0, x1, -y1, -y0), ld.top, ld.min_lift_z))
    stance_src = [j for j in range(6) if j not in s.swing]
    stance_dst = [j for j in range(6) if j not in dst_swing]
    look = np.array([s.look_lift[stance_src.index(legs[j])] for j in stance_dst])
    mass, px, py, pz = s.payload
    obstacles = tuple(Obstacle(legs[o.leg], (o.box[0], o.box[1], -o.box[3], -o.box[2]),
                               o.top, o.bottom) for o in s.obstacles)
    return PaceSetting(Knot(start.body * flip, -start.roll, start.pitch, feet), dst_swing,
                       tuple(landings), look, s.w_mid, s.angle_margin, s.limits,
                       s.guess_advance, payload=(mass, px, -py, pz), obstacles=obstacles)


def _a_setting(swing) -> PaceSetting:
    body = np.array([1.0, 2.0, 1.14])
    feet = rest_feet_world((1.0, 2.0), 0.0)
    landings = []
    for j in swing:
        x, y = feet[j, 0] + 0.3, feet[j, 1]
        landings.append(Landing((0, 0), (x - 0.2, x + 0.2, y - 0.1, y + 0.15), 0.05 * j,
                                0.1 + 0.01 * j))
    # 30 cm blocks ahead of legs 1 and 4 and beside leg 1 (a slot left unused).
    obstacles = tuple(Obstacle(j, (feet[j, 0] + dx, feet[j, 0] + dx + 0.5,
                                   feet[j, 1] + dy, feet[j, 1] + 0.4), 0.3, -1.0)
                      for j, dx, dy in ((0, 0.1, -0.3), (0, -0.3, 0.1), (3, 0.1, -0.3)))
    assert len(obstacles) < Formulation().obstacle_slots
    return PaceSetting(Knot(body, 0.01, -0.02, feet), swing, tuple(landings),
                       np.array([0.1, 0.12, 0.14]), 0.01, 0.001, Limits(), 0.15,
                       payload=PAYLOAD, obstacles=obstacles)


def _for(pp, s: PaceSetting) -> PaceSetting:
    """``s`` as a plain problem takes it: without obstacle boxes."""
    return s if pp.obstacle_slots else replace(s, obstacles=())


def _configured(pp, s):
    s = _for(pp, s)
    pp.configure(s)
    pp.initial_guess(s)
    prob = pp.problem
    return prob.p.copy(), prob.x0.copy(), prob.lbx.copy(), prob.ubx.copy()


def test_a_translated_setting_moves_parameters_guess_and_bounds_by_the_translation_maps(form):
    d = np.array([0.7, -0.3, 0.2])
    for swing, pp in pace_problems(form).items():
        s = _a_setting(swing)
        moved = PaceSetting(
            Knot(s.start.body + d, s.start.roll, s.start.pitch, s.start.feet + d), swing,
            tuple(Landing(ld.block, (ld.box[0] + d[0], ld.box[1] + d[0], ld.box[2] + d[1],
                                     ld.box[3] + d[1]), ld.top + d[2], ld.min_lift_z + d[2])
                  for ld in s.landings), s.look_lift, s.w_mid, s.angle_margin, s.limits,
            s.guess_advance, payload=s.payload, obstacles=tuple(Obstacle(o.leg, (
                o.box[0] + d[0], o.box[1] + d[0], o.box[2] + d[1], o.box[3] + d[1]),
                o.top + d[2], o.bottom + d[2]) for o in s.obstacles))
        p0, x0, lo0, hi0 = _configured(pp, s)
        p1, x1, lo1, hi1 = _configured(pp, moved)
        np.testing.assert_allclose(p1, p0 + pp.p_translation @ d, atol=1e-12)
        np.testing.assert_allclose(x1, x0 + pp.translation @ d, atol=1e-12)
        finite = np.isfinite(lo0)
        assert finite.any()
        np.testing.assert_allclose(lo1[finite], (lo0 + pp.translation @ d)[finite], atol=1e-12)
        np.testing.assert_allclose(hi1[finite], (hi0 + pp.translation @ d)[finite], atol=1e-12)


def test_a_mirrored_setting_configures_the_other_tripod_as_the_mirror_map_says(form):
    legs = mirror_legs(PTINTO.edge_azimuths)
    problems = pace_problems(form)
    a, b = problems[TRIPODS[0]], problems[TRIPODS[1]]
    s = _a_setting(TRIPODS[0])
    p_a, x_a, _, _ = _configured(a, s)
    bounds_a = a.problem.lbg.copy(), a.problem.ubg.copy()
    p_b, x_b, _, _ = _configured(b, _mirrored(s, TRIPODS[1], legs))
    np.testing.assert_allclose(p_b, b.mirror.p @ p_a, atol=1e-12)
    np.testing.assert_allclose(x_b, b.mirror.x @ x_a, atol=1e-12)
    # The constraints' bounds (a used box's clearances, an unused one's none) permute too.
    for mine, theirs in zip((b.problem.lbg, b.problem.ubg), bounds_a, strict=True):
        np.testing.assert_array_equal(mine, theirs[b.mirror.g])


def test_a_solved_pace_decodes_into_its_five_sections_from_the_start():
    swing = TRIPODS[0]
    pp = pace_problems(Formulation())[swing]
    s = _a_setting(swing)
    _configured(pp, s)
    sol = pp.problem.solution(pp.problem.x0, 0.0, 0, "guess", None)
    knots = pp.decode(sol, s)
    assert [k for k, _ in knots] == ["raise", "progress", "lower", "angles", "height"]
    lowered = dict(knots)["lower"]
    np.testing.assert_allclose(lowered.feet[list(swing), 2], [ld.top for ld in s.landings])
    stance = [j for j in range(6) if j not in swing]
    np.testing.assert_allclose(lowered.feet[stance], s.start.feet[stance])


def test_a_group_declared_without_rules_is_an_error():
    nlp = NLPBuilder()
    with pytest.raises(ValueError, match="without rules"):
        nlp.variable("x", 3, None)
    with pytest.raises(ValueError, match="without rules"):
        nlp.parameter("p", 3, None)


def test_a_layout_that_does_not_fit_its_vector_is_an_error():
    with pytest.raises(ValueError, match="does not fit"):
        translation_matrix({"feet": slice(0, 12)}, {"feet": Var(points((0, 2, 4)))}, 12)


def test_a_pace_group_without_a_guess_or_value_is_named_before_any_build():
    from ptinto_opt.planners.optimiser.variables import SCALAR, Param, missing_rules

    rules_x = {"a": Var(SCALAR, lambda s: 0.0), "b": Var(SCALAR)}
    rules_p = {"p": Param(SCALAR, lambda s: 1.0), "q": Param(SCALAR)}
    assert missing_rules(rules_x, rules_p) == ["b", "q"]
    assert missing_rules({"a": rules_x["a"]}, {"p": rules_p["p"]}) == []


def test_constraint_groups_need_rules_of_a_known_kind():
    from ptinto_opt.planners.optimiser.sections import Group

    with pytest.raises(ValueError, match="without rules"):
        NLPBuilder().constrain("g", ca.SX.sym("x"), None)
    with pytest.raises(ValueError, match="unknown constraint group kind"):
        Group("friction", False)
