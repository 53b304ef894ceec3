"""The pace NLP: what moving or mirroring a whole pace does to its variables."""

from __future__ import annotations

import casadi as ca
import numpy as np

from ptinto_opt.geometry import PTINTO, TRIPODS
from ptinto_opt.ground import rest_feet_world
from ptinto_opt.optimiser.formulation import mirror_legs, pace_problems
from ptinto_opt.optimiser.params import Formulation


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
    x = np.concatenate([body, [0.1, 0.1, 0.1], body + [0.2, 0, 0],
                        rest_feet_world((1.3, 2.0), 0.0)[[0, 2, 4], :2].ravel(),
                        body + [0.3, 0, 0], [0.01, 0.02], [0.0], body + [0.3, 0, 0], [0.2]])
    return x + rng.normal(0, 0.01, x.size), prob.p.copy()


def test_moving_a_pace_moves_its_variables_by_the_translation_map():
    rng = np.random.default_rng(3)
    for pp in pace_problems(Formulation()).values():
        prob = pp.problem
        fg = _fg(prob)
        x, p = _pace_point(prob, rng)
        d = np.array([0.7, -0.3, 0.2])
        prob.set_param("start/body", p[prob.p_groups["start/body"]] + d)
        prob.set_param("start/feet", p[prob.p_groups["start/feet"]].reshape(6, 3) + d)
        prob.set_param("land/top", p[prob.p_groups["land/top"]] + d[2])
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


def test_one_tripods_pace_read_through_the_mirror_is_the_other_tripods():
    rng = np.random.default_rng(4)
    problems = pace_problems(Formulation())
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
