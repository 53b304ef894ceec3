"""The CasADi closed-form inverse geometry equals the numpy one and inverts the FK."""

import numpy as np

from ptinto_opt.planners.optimiser.legik import LegInverse, leg_constants
from ptinto_opt.robot.geometry import PTINTO, angles_from_feet_local, feet_local, leg_points_local
from ptinto_opt.robot.model import default_model


def test_leg_constants_read_from_the_model_match_the_geometry_record():
    k = leg_constants(default_model())
    np.testing.assert_allclose(k.v1, PTINTO.v1_local, atol=1e-12)
    np.testing.assert_allclose(k.a1_sign, PTINTO.a1_sign)
    assert abs(k.femur - PTINTO.femur) < 1e-12 and abs(k.tibia - PTINTO.tibia) < 1e-12


def _random_angles(seed: int, n: int):
    """``n`` random admissible angle sets (6, 3), each with the legs whose foot lies
    outboard of its edge (the NLP's branch of the inverse)."""
    rng = np.random.default_rng(seed)
    lo, hi = np.asarray(PTINTO.angle_min), np.asarray(PTINTO.angle_max)
    for _ in range(n):
        angles = rng.uniform(lo, hi, size=(6, 3))
        u = PTINTO.femur * np.sin(angles[:, 1]) + PTINTO.tibia * np.sin(angles[:, 2] -
                                                                          angles[:, 1])
        yield angles, np.nonzero(u > 1e-6)[0]


def test_casadi_inverse_recovers_random_admissible_angles():
    ik = LegInverse(default_model())
    for angles, branch in _random_angles(3, 200):
        feet = feet_local(angles)
        np.testing.assert_allclose(angles_from_feet_local(feet), angles, atol=1e-9)
        for j in branch:
            got = np.array(ik.angles(j, feet[j])).ravel()
            np.testing.assert_allclose(got, angles[j], atol=1e-9)


def test_casadi_knee_is_the_knee_of_the_inverse_angles():
    ik = LegInverse(default_model())
    for angles, branch in _random_angles(5, 100):
        pts = leg_points_local(angles)
        for j in branch:
            got = np.array(ik.knee(j, pts.foot[j])).ravel()
            np.testing.assert_allclose(got, pts.knee[j], atol=1e-9)
