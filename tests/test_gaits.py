"""Paces that swing one leg, two legs or a tripod (PTINTO.md section 10): the support
polygon's margins, the pace problems of every swing set, and paces planned with them."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from ptinto_opt.planners.optimiser.densify import Knot
from ptinto_opt.planners.optimiser.formulation import built_problems, pace_problem
from ptinto_opt.planners.optimiser.pace import PacePlanner
from ptinto_opt.planners.optimiser.params import Formulation, Limits
from ptinto_opt.planners.optimiser.setting import Landing, PaceSetting
from ptinto_opt.planners.optimiser.support import polygon_margins, triangle_margins
from ptinto_opt.planners.optimiser.swing_sets import (
    around_body,
    check_swing,
    gait_sets,
    next_swing,
    standing,
    swing_sets,
)
from ptinto_opt.robot.geometry import PTINTO, TRIPODS
from ptinto_opt.robot.model import com_local
from ptinto_opt.robot.trajectory import State, Trajectory
from ptinto_opt.statics.margins import support_margin
from ptinto_opt.statics.start import start_pose
from ptinto_opt.terrain.ground import load_terrain, rest_feet_world
from ptinto_opt.verify.checker import check_trajectory


def _margins(point, corners) -> np.ndarray:
    """polygon_margins of a point (2,) and corners (k, 2), numerically."""
    return np.array(polygon_margins(ca.DM(point), ca.DM(np.asarray(corners).T))).ravel()


# A convex pentagon and quadrilateral (counter-clockwise) [m].
PENTAGON = np.array([[1.0, 0.0], [0.5, 0.9], [-0.6, 0.8], [-0.9, -0.3], [0.2, -1.0]])
QUAD = np.array([[0.8, -0.6], [0.9, 0.7], [-0.7, 0.9], [-0.8, -0.8]])


def test_the_polygon_margins_of_a_triangle_are_the_triangle_margins():
    rng = np.random.default_rng(1)
    for _ in range(20):
        tri, point = rng.normal(size=(3, 2)), rng.normal(size=2)
        for corners in (tri, tri[::-1]):  # either orientation
            want = np.array(triangle_margins(ca.DM(point), ca.DM(corners.T))).ravel()
            np.testing.assert_array_equal(_margins(point, corners), want)


@pytest.mark.parametrize("poly", [PENTAGON, QUAD], ids=["pentagon", "quadrilateral"])
def test_the_least_polygon_margin_is_the_distance_to_the_hull(poly):
    rng = np.random.default_rng(2)
    inside = outside = 0
    for point in rng.uniform(-1.3, 1.3, size=(300, 2)):
        hull = support_margin(point, poly)  # the checker's margin over the convex hull
        for corners in (poly, poly[::-1], np.roll(poly, 2, axis=0)):
            least = _margins(point, corners).min()
            assert np.sign(least) == np.sign(hull)
            if hull > 0:  # inside: the least edge distance is the distance to the hull
                assert least == pytest.approx(hull, abs=1e-12)
            else:  # outside: no edge line is farther than the hull itself
                assert -least <= -hull + 1e-12
        inside += hull > 0
        outside += hull < 0
    assert inside > 30 and outside > 30  # both cases were seen
    # Straight out from an edge's middle the distance is exact outside too.
    a, b = poly[0], poly[1]
    n = np.array([b[1] - a[1], a[0] - b[0]]) / np.linalg.norm(b - a)  # outward (CCW)
    out = 0.5 * (a + b) + 0.2 * n
    assert _margins(out, poly).min() == pytest.approx(-0.2, abs=1e-12)
    assert support_margin(out, poly) == pytest.approx(-0.2, abs=1e-12)


def test_every_swing_set_leaves_a_support_and_its_look_ahead_too():
    sets = swing_sets()
    assert len(sets) == 6 + 15 + 2 and len(set(sets)) == len(sets)
    assert around_body(range(6)) == (0, 1, 2, 3, 4, 5)  # 1, 2, 3 left; 4, 5, 6 right
    for swing in sets:
        nxt = next_swing(swing)
        assert len(nxt) == len(swing)
        for s in (swing, nxt):  # at least three stand; exactly three only on a tripod
            legs = standing(s)
            assert len(legs) >= 3 and (len(legs) > 3 or legs in TRIPODS)
    assert next_swing(TRIPODS[0]) == TRIPODS[1] and next_swing(TRIPODS[1]) == TRIPODS[0]
    assert [next_swing((j,)) for j in range(6)] == [(1,), (2,), (3,), (4,), (5,), (0,)]
    assert next_swing((0, 3)) == (1, 4) and next_swing((2, 5)) == (0, 3)
    for bad in ((0, 1, 2), (0, 2, 3), (), (1, 1), (0, 6)):
        with pytest.raises(ValueError):
            check_swing(bad)


def test_the_gait_rules_give_the_sets_that_stand_front_legs_first():
    feet, body = rest_feet_world((0.0, 0.0), 0.0), np.zeros(2)
    after_135 = dict(last=TRIPODS[0], upcoming=TRIPODS[1], feet=feet, body_xy=body)
    # The wave swings a leg that stood, the ripple an opposite pair; front legs first.
    assert gait_sets("wave", direction=0.0, **after_135) == ((5,), (1,), (3,))
    assert gait_sets("ripple", direction=0.0, **after_135) == ((0, 3), (2, 5), (1, 4))
    assert gait_sets("tripod", direction=0.0, **after_135) == ()  # a tripod is next
    # Going backwards, the rear legs lead; going left, legs 1, 2, 3.
    assert gait_sets("wave", None, TRIPODS[0], feet, body, np.pi) == (
        (2,), (3,), (1,), (4,), (0,), (5,))
    assert gait_sets("ripple", None, (0,), feet, body, np.pi / 2) == (
        (1, 4), (0, 3), (2, 5))
    # After one leg: the tripods, the one whose triangle holds the body centre further
    # first; the state's own next leg is never given again.
    ahead = body + [0.3, 0.0]
    ranked = gait_sets("tripod", (0,), (1,), feet, ahead, 0.0)
    margins = [support_margin(ahead, feet[list(standing(s)), :2]) for s in ranked]
    assert sorted(ranked) == sorted(TRIPODS) and margins[0] > margins[1]
    assert (1,) not in gait_sets("wave", (0,), (1,), feet, body, 0.0)
    # A set whose standing feet do not surround the body centre is left out.
    off = body + [0.0, 0.9]  # beyond the edge between feet 1 and 3, on the left
    assert (1,) not in gait_sets("wave", None, TRIPODS[0], feet, off, 0.0)
    with pytest.raises(ValueError, match="gait"):
        gait_sets("gallop", None, TRIPODS[0], feet, body, 0.0)


def _groups(pp, kind: str) -> dict[str, int]:
    return {n: s.stop - s.start for n, s in pp.problem.g_groups.items()
            if n.endswith(f"/{kind}")}


def test_a_pace_problem_bounds_the_com_by_the_polygon_of_the_feet_that_stand():
    """Raise, progress and lower: one margin per standing foot's edge; angles, height
    and the look-ahead: one per edge of the next pace's support; a non-tripod problem is
    built on request only, and the same object is handed out again."""
    form = Formulation(samples=1, w_travel=0.25)  # a record no other test builds
    assert not [pp for pp in built_problems() if pp.form == form]
    for swing in ((2,), (0, 3), (0, 1)):
        pp = pace_problem(form, swing)
        assert pace_problem(form, swing[::-1]) is pp
        stand, after = len(standing(swing)), len(standing(pp.look_swing))
        margins = _groups(pp, "stability")
        assert margins and all(
            n == (stand if name.split("/")[0] in ("raise", "progress", "lower") else after)
            for name, n in margins.items())
        assert _groups(pp, "angles") and set(_groups(pp, "angles").values()) == {18}
        assert pp.problem.x_slice("raise/lift_z").stop - pp.problem.x_slice(
            "raise/lift_z").start == len(swing)
        assert pp.problem.p_rules["look/lift"].layout.legs == pp.look_swing
    # Only the sets asked for are built: no tripod of this formulation, no other set.
    assert sorted(pp.swing for pp in built_problems() if pp.form == form) == [
        (0, 1), (0, 3), (2,)]


def _stability_rows(pp, stage: str, swing) -> tuple[np.ndarray, np.ndarray]:
    """A pace problem's stability rows of ``{stage}/1`` at its initial guess from the rest
    pose (landings 30 cm ahead on the floor, the body level), and the margins of the CoM
    there over the feet standing before landing (raise) and after (angles), (k,) each."""
    feet = rest_feet_world((1.0, 2.0), 0.0)
    body = np.array([1.0, 2.0, PTINTO.body_height])
    landings = tuple(Landing((0, 0), (f[0] + 0.25, f[0] + 0.35, f[1] - 0.05, f[1] + 0.05),
                             0.0, 0.05) for f in feet[list(pp.swing)])
    s = PaceSetting(Knot(body, 0.0, 0.0, feet, 0.0), pp.swing, landings,
                    np.full(len(pp.look_swing), 0.05), 0.01, 0.0, Limits(), 0.1)
    pp.configure(s)
    pp.initial_guess(s)
    prob = pp.problem
    fg = ca.Function("fg", [prob.nlp["x"], prob.nlp["p"]], [prob.nlp["g"]])
    g = np.array(fg(prob.x0, prob.p)).ravel()
    angles = g[prob.g_groups[f"{stage}/1/angles"]].reshape(6, 3)
    x = prob.x0
    if stage == "raise":  # the standing feet have not moved
        centre, corners = x[prob.x_slice("raise/body")], feet[list(standing(pp.swing))]
    else:  # the swing feet landed (roll and pitch still 0 in the guess)
        landed = feet.copy()
        landed[list(pp.swing), :2] = x[prob.x_slice("progress/landing_xy")].reshape(-1, 2)
        centre = x[prob.x_slice("lower/body")]
        corners = landed[list(standing(pp.look_swing))]
    com = centre[:2] + com_local(angles)[:2]
    return g[prob.g_groups[f"{stage}/1/stability"]], _margins(com, corners[:, :2])


@pytest.mark.parametrize("swing", [(2,), (0, 3), (0, 4), TRIPODS[0]])
def test_the_margins_are_the_com_s_over_the_feet_standing_before_and_after_landing(swing):
    pp = pace_problem(Formulation(samples=1), swing, dense_evals=False)
    for stage in ("raise", "angles"):
        got, want = _stability_rows(pp, stage, swing)
        np.testing.assert_allclose(got, want, atol=1e-9)
        assert got.min() > 0.0  # the body centre over the rest pose's support


def test_the_rest_pose_s_support_polygons_are_their_hulls():
    """Taken around the body, the standing feet of every swing set make a convex polygon
    at rest: its margins are the hull's, the margin the checker certifies."""
    feet = rest_feet_world((0.0, 0.0), 0.0)[:, :2]
    for swing in swing_sets():
        corners = feet[list(standing(swing))]
        for point in ((0.0, 0.0), (0.3, -0.2), (-0.4, 0.5)):
            hull = support_margin(point, corners)
            if hull > 0:
                assert _margins(point, corners).min() == pytest.approx(hull, abs=1e-12)


def test_the_tripod_problems_keep_their_layout():
    """Three margins per sample, the stance tripod's before landing and the landed
    tripod's after; the look-ahead lifts the stance; 25 variables."""
    form = Formulation()
    n, half = form.samples, max(1, form.samples // 2)
    stages = [("raise", n), ("progress", n), ("lower", n), ("angles", half),
              ("height", half), ("look_raise", n), ("look_progress", n)]
    names = [f"{s}/{k}/{kind}" for s, m in stages for k in range(1, m + 1)
             for kind in ("angles", "stability")]
    for swing in TRIPODS:
        pp = pace_problem(form, swing)
        assert list(pp.problem.g_groups) == names
        assert set(_groups(pp, "stability").values()) == {3}
        assert pp.look_swing == pp.stance and pp.mirror is not None
        assert len(pp.problem.x0) == 25 and len(pp.problem.lbg) == len(names) // 2 * 21


def _rest(terrain) -> tuple[Knot, Trajectory]:
    pose = start_pose(terrain, terrain.start_xy)
    first = State(1, "raise", pose.body_pos, pose.body_rot, pose.angles, pose.feet,
                  np.ones(6, dtype=bool))
    return Knot(pose.body_pos, 0.0, 0.0, pose.feet, 0.0), Trajectory.from_states([first])


def _walk(planner: PacePlanner, terrain, swings) -> list[Trajectory]:
    """The rest row and each pace's rows, planned from the rest pose with ``swings``."""
    start, row = _rest(terrain)
    out = [row]
    for pace, swing in enumerate(swings, 1):
        plan = planner.plan_pace(pace, start, out[-1].slice(len(out[-1]) - 1),
                                 planner.first_solver, swing=swing)
        out.append(plan.traj)
        start = plan.end
    return out


@pytest.mark.parametrize("swing", [(2,), (0, 3)], ids=["wave", "ripple"])
def test_a_pace_swinging_one_or_two_legs_is_planned_and_certified(swing):
    terrain = load_terrain("flat")
    rest, rows = _walk(PacePlanner(terrain), terrain, [swing])
    legs = list(swing)
    unsupported = ~rows.supp
    assert (unsupported.any(axis=0) == np.isin(range(6), legs)).all()
    swinging = np.isin(rows.section, ["raise", "progress"])
    assert swinging.any() and (unsupported[swinging][:, legs]).all()
    assert (rows.supp.sum(axis=1) >= 3).all()
    advance = rows.feet_world[-1, legs, 0] - rest.feet_world[0, legs, 0]
    assert (advance > 0.05).all(), advance
    others = [j for j in range(6) if j not in swing]
    np.testing.assert_allclose(rows.feet_world[-1, others], rest.feet_world[0, others],
                               atol=1e-9)
    report = check_trajectory(Trajectory.concatenate([rest, rows]), terrain)
    assert report.ok, report.problems
    assert report.min_margin_m >= PacePlanner(terrain).params.limits.stability_margin - 1e-9


@pytest.mark.parametrize("name", ["flat", "paper"])
def test_naming_the_tripod_plans_the_paces_the_tripod_rule_plans(name):
    terrain = load_terrain(name)
    paces = 3
    ruled = _walk(PacePlanner(terrain), terrain, [None] * paces)
    named = _walk(PacePlanner(terrain), terrain, [TRIPODS[k % 2] for k in range(paces)])
    for a, b in zip(ruled, named, strict=True):
        np.testing.assert_array_equal(a.supp, b.supp)
        np.testing.assert_array_equal(a.body_pos, b.body_pos)
        np.testing.assert_array_equal(a.feet_world, b.feet_world)
        np.testing.assert_array_equal(a.angles, b.angles)
    assert (~ruled[1].supp[:, list(TRIPODS[0])]).any(axis=0).all()  # pace 1: {1,3,5}


def test_the_solid_twin_of_a_swing_set_is_its_own():
    """The repair keeping tibias out of blocks has a problem for any swing set."""
    planner = PacePlanner(load_terrain("flat"))
    params = planner.params
    pp = pace_problem(params.problem_formulation, (1, 4), params.solver.dense_evals)
    twin = planner.families.solid_twin(pp)
    assert twin is not None and twin.swing == (1, 4) and twin.form.solid
    assert twin.obstacle_slots == params.formulation.obstacle_slots > 0
    assert twin.problem.x_groups.keys() == pp.problem.x_groups.keys()


@pytest.mark.parametrize("method", ["optimised", "baseline"])
def test_a_tripod_run_s_summary_counts_every_pace_a_tripod_pace(method):
    from ptinto_opt.planners.methods import run_method
    from ptinto_opt.runs.export import certified_summary

    terrain = load_terrain("flat")
    record = certified_summary(run_method(method, terrain, max_paces=3), terrain)
    assert record["checker_ok"] and record["paces"] == 3
    assert record["gait_paces"] == {"1": 0, "2": 0, "3": 3}


def test_the_summary_counts_the_paces_by_their_swing_sets_whole_or_streamed():
    from ptinto_opt.runs.certify import StreamCertifier
    from ptinto_opt.runs.export import certified_summary
    from ptinto_opt.runs.metrics import gait_paces, swing_legs
    from ptinto_opt.runs.result import RunResult

    terrain = load_terrain("flat")
    parts = _walk(PacePlanner(terrain), terrain, [(2,), (3,), TRIPODS[0]])
    traj = Trajectory.concatenate(parts)
    swings = swing_legs(traj)
    assert [tuple(np.flatnonzero(swings[p])) for p in (1, 2, 3)] == [(2,), (3,), (0, 2, 4)]
    record = certified_summary(RunResult("optimised", "flat", "paces_exhausted", "three "
                                         "paces", 3, traj, 0.1), terrain)
    assert record["checker_ok"], record["checker_problems"]
    assert record["gait_paces"] == {"1": 2, "2": 0, "3": 1}
    cert = StreamCertifier(terrain, lambda text: None)
    for a in range(0, len(traj), 37):  # parts that cut paces
        cert.add(traj.slice(a, a + 37))
    assert cert.gait_paces() == record["gait_paces"]
    assert gait_paces([np.zeros(6, dtype=bool)]) == {"1": 0, "2": 0, "3": 0}
