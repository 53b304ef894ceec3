"""The pace NLP: what moving a whole pace does to its variables."""

from __future__ import annotations

import casadi as ca
import numpy as np

from ptinto_opt.ground import rest_feet_world
from ptinto_opt.optimiser.planner import DEFAULT_PARAMS, pace_problems


def test_moving_a_pace_moves_its_variables_by_the_translation_map():
    rng = np.random.default_rng(3)
    for pp in pace_problems(DEFAULT_PARAMS).values():
        prob = pp.problem
        fg = ca.Function("fg", [prob.nlp["x"], prob.nlp["p"]], [prob.nlp["f"], prob.nlp["g"]])
        body = np.array([1.0, 2.0, 1.14])
        feet = rest_feet_world((1.0, 2.0), 0.0)
        prob.set_param("start/body", body)
        prob.set_param("start/roll_pitch", [0.01, -0.02])
        prob.set_param("start/feet", feet)
        prob.set_param("land/top", [0.0, 0.05, 0.1])
        prob.set_param("look/lift", [0.1, 0.1, 0.1])
        prob.set_param("w/mid", 0.01)
        p = prob.p.copy()
        x = np.concatenate([body, [0.1, 0.1, 0.1], body + [0.2, 0, 0],
                            rng.uniform(0, 3, 6), body + [0.3, 0, 0], [0.01, 0.02], [0.0],
                            body + [0.3, 0, 0], [0.2]])
        x = x + rng.normal(0, 0.01, x.size)
        d = np.array([0.7, -0.3, 0.2])
        prob.set_param("start/body", body + d)
        prob.set_param("start/feet", feet + d)
        prob.set_param("land/top", np.array([0.0, 0.05, 0.1]) + d[2])
        f0, g0 = fg(x, p)
        f1, g1 = fg(x + pp.translation @ d, prob.p)
        np.testing.assert_allclose(float(f1), float(f0), atol=1e-9)
        np.testing.assert_allclose(np.array(g1).ravel(), np.array(g0).ravel(), atol=1e-9)
        # and not a map that moves nothing: the bodies do move
        assert np.allclose(pp.translation[prob.x_slice("raise/body")], np.eye(3))
