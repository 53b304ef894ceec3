"""The CasADi closed-form inverse geometry equals the numpy one and inverts the FK."""

import numpy as np

from ptinto_opt.geometry import PTINTO, angles_from_feet_local, feet_local, leg_points_local
from ptinto_opt.model import default_model
from ptinto_opt.optimiser.legik import LegInverse, leg_constants


def test_leg_constants_read_from_the_model_match_the_geometry_record():
    k = leg_constants(default_model())
    np.testing.assert_allclose(k.v1, PTINTO.v1_local, atol=1e-12)
    np.testing.assert_allclose(k.a1_sign, PTINTO.a1_sign)
    assert abs(k.femur - PTINTO.femur) < 1e-12 and abs(k.tibia - PTINTO.tibia) < 1e-12


def test_casadi_inverse_recovers_random_admissible_angles():
    ik = LegInverse(default_model())
    rng = np.random.default_rng(3)
    lo, hi = np.asarray(PTINTO.angle_min), np.asarray(PTINTO.angle_max)
    for _ in range(200):
        angles = rng.uniform(lo, hi, size=(6, 3))
        feet = feet_local(angles)
        u = PTINTO.femur * np.sin(angles[:, 1]) + PTINTO.tibia * np.sin(angles[:, 2] -
                                                                          angles[:, 1])
        np.testing.assert_allclose(angles_from_feet_local(feet), angles, atol=1e-9)
        for j in np.nonzero(u > 1e-6)[0]:  # feet inboard of their edge: not the NLP's branch
            got = np.array(ik.angles(j, feet[j])).ravel()
            np.testing.assert_allclose(got, angles[j], atol=1e-9)


def test_casadi_knee_is_the_knee_of_the_inverse_angles():
    ik = LegInverse(default_model())
    rng = np.random.default_rng(5)
    lo, hi = np.asarray(PTINTO.angle_min), np.asarray(PTINTO.angle_max)
    for _ in range(100):
        angles = rng.uniform(lo, hi, size=(6, 3))
        pts = leg_points_local(angles)
        u = PTINTO.femur * np.sin(angles[:, 1]) + PTINTO.tibia * np.sin(angles[:, 2] -
                                                                          angles[:, 1])
        for j in np.nonzero(u > 1e-6)[0]:  # the NLP's branch, as above
            got = np.array(ik.knee(j, pts.foot[j])).ravel()
            np.testing.assert_allclose(got, pts.knee[j], atol=1e-9)
