"""The CasADi kinematics against Pinocchio, finite differences and the closed form."""

from __future__ import annotations

import dataclasses

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest

from ptinto_opt.planners.optimiser.symbolic import FRAME_OUTPUTS, SymbolicKinematics, rot_rpy
from ptinto_opt.robot.geometry import DEG, PTINTO, leg_points_local
from ptinto_opt.robot.model import RobotModel, com_local, default_model

N_CONFIGS = 200


@pytest.fixture(scope="module")
def kin() -> SymbolicKinematics:
    return SymbolicKinematics(default_model())


def _random_angles(rng: np.random.Generator, n: int, geo=PTINTO, outside=10 * DEG):
    lo = np.asarray(geo.angle_min) - outside
    hi = np.asarray(geo.angle_max) + outside
    return rng.uniform(lo, hi, size=(n, 6, 3))


def _random_rotation(rng: np.random.Generator) -> np.ndarray:
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    return pin.Quaternion(q[3], q[0], q[1], q[2]).toRotationMatrix()  # w, x, y, z


def _np(x) -> np.ndarray:
    return np.array(x, dtype=float)


def test_world_frames_and_com_match_pinocchio(kin):
    robot = kin.robot
    rng = np.random.default_rng(1)
    angles = _random_angles(rng, N_CONFIGS)
    worst = 0.0
    for a in angles:
        pos, rot = rng.uniform(-3, 3, size=3), _random_rotation(rng)
        q = robot.configuration(pos, rot, a)
        ref = robot.frames_world(q)
        out = kin.frames_world(pos, rot, a.reshape(18))
        for kind, val in zip(FRAME_OUTPUTS, out, strict=True):
            worst = max(worst, np.abs(_np(val).T - ref[kind]).max())
        worst = max(worst, np.abs(_np(kin.com_world(pos, rot, a.reshape(18))).ravel()
                                  - robot.com_world(q)).max())
    assert worst < 1e-9


def test_local_frames_and_com_match_pinocchio(kin):
    robot = kin.robot
    rng = np.random.default_rng(2)
    for a in _random_angles(rng, N_CONFIGS):
        q = robot.configuration(np.zeros(3), np.eye(3), a)
        ref = robot.frames_world(q)
        out = kin.frames_local(a.reshape(18))
        for kind, val in zip(FRAME_OUTPUTS, out, strict=True):
            np.testing.assert_allclose(_np(val).T, ref[kind], rtol=0, atol=1e-9)
        np.testing.assert_allclose(_np(kin.com_local(a.reshape(18))).ravel(),
                                   robot.com_world(q), rtol=0, atol=1e-9)


def test_closed_form_agrees(kin):
    rng = np.random.default_rng(3)
    angles = _random_angles(rng, N_CONFIGS)
    pts = leg_points_local(angles)
    com = com_local(angles)
    for n, a in enumerate(angles):
        out = dict(zip(FRAME_OUTPUTS, kin.frames_local(a.reshape(18)), strict=True))
        for kind in FRAME_OUTPUTS:
            np.testing.assert_allclose(_np(out[kind]).T, getattr(pts, kind)[n], atol=1e-9)
        np.testing.assert_allclose(_np(kin.com_local(a.reshape(18))).ravel(), com[n],
                                   atol=1e-9)
        for j in range(6):
            np.testing.assert_allclose(_np(kin.leg_foot_local(j)(a[j])).ravel(),
                                       pts.foot[n, j], atol=1e-9)
            legs = kin.leg_frames_local(j)(a[j])
            for kind, val in zip(FRAME_OUTPUTS, legs, strict=True):
                np.testing.assert_allclose(_np(val).ravel(), getattr(pts, kind)[n, j],
                                           atol=1e-9)


def test_model_is_walked_not_copied():
    """A different geometry (generated URDF) gives kinematics matching its own model."""
    geo = dataclasses.replace(PTINTO, femur=0.8, tibia=1.2, edge_radius=0.5, v1_z=0.05,
                              femur_mass=5.0, tibia_mass=9.0)
    robot = RobotModel(urdf_path=None, geo=geo)
    kin = SymbolicKinematics(robot)
    rng = np.random.default_rng(4)
    for a in _random_angles(rng, 20, geo):
        pos, rot = rng.uniform(-1, 1, size=3), _random_rotation(rng)
        q = robot.configuration(pos, rot, a)
        ref = robot.frames_world(q)
        foot = _np(kin.frames_world(pos, rot, a.reshape(18))[0]).T
        np.testing.assert_allclose(foot, ref["foot"], atol=1e-9)
        np.testing.assert_allclose(_np(kin.com_world(pos, rot, a.reshape(18))).ravel(),
                                   robot.com_world(q), atol=1e-9)
    assert kin.total_mass == pytest.approx(geo.total_mass)


def test_rot_rpy_matches_pinocchio():
    rng = np.random.default_rng(5)
    for rpy in rng.uniform(-np.pi, np.pi, size=(50, 3)):
        r = _np(rot_rpy(*rpy))
        np.testing.assert_allclose(r, pin.rpy.rpyToMatrix(*rpy), atol=1e-12)
        np.testing.assert_allclose(r.T @ r, np.eye(3), atol=1e-12)
        assert np.linalg.det(r) == pytest.approx(1.0)


def _central_fd(f, x: np.ndarray, step: float = 1e-6) -> np.ndarray:
    cols = []
    for i in range(x.size):
        e = np.zeros_like(x)
        e[i] = step
        cols.append((f(x + e) - f(x - e)) / (2 * step))
    return np.stack(cols, axis=1)


def test_jacobians_match_finite_differences(kin):
    """d(feet, com in the world)/d(body position, roll-pitch-yaw, angles)."""
    z = ca.SX.sym("z", 3 + 3 + 18)
    pos, rpy, ang = z[:3], z[3:6], z[6:]
    rot = rot_rpy(rpy[0], rpy[1], rpy[2])
    out = ca.vertcat(ca.vec(kin.frames_world(pos, rot, ang)[0]),
                     kin.com_world(pos, rot, ang))
    f = ca.Function("f", [z], [out])
    jac = ca.Function("jac_f", [z], [ca.jacobian(out, z)])
    rng = np.random.default_rng(6)
    for _ in range(20):
        z0 = np.concatenate([rng.uniform(-2, 2, 3), rng.uniform(-1.0, 1.0, 3),
                             _random_angles(rng, 1).reshape(18)])
        j_ad = _np(jac(z0))
        j_fd = _central_fd(lambda v: _np(f(v)).ravel(), z0)
        np.testing.assert_allclose(j_ad, j_fd, rtol=1e-6, atol=1e-8)


def test_local_jacobian_and_mx_embedding(kin):
    """The helpers embed in MX graphs and give the same values and Jacobians as SX."""
    a_mx = ca.MX.sym("a", 18)
    feet_mx = ca.vec(kin.frames_local(a_mx)[0])
    f_mx = ca.Function("f_mx", [a_mx], [feet_mx, ca.jacobian(feet_mx, a_mx)])
    a_sx = ca.SX.sym("a", 18)
    feet_sx = ca.vec(kin.frames_local(a_sx)[0])
    f_sx = ca.Function("f_sx", [a_sx], [feet_sx, ca.jacobian(feet_sx, a_sx)])
    rng = np.random.default_rng(7)
    for a in _random_angles(rng, 10):
        v_mx, j_mx = f_mx(a.reshape(18))
        v_sx, j_sx = f_sx(a.reshape(18))
        np.testing.assert_allclose(_np(v_mx), _np(v_sx), atol=1e-12)
        np.testing.assert_allclose(_np(j_mx), _np(j_sx), atol=1e-12)
        j_fd = _central_fd(lambda v: _np(f_sx(v)[0]).ravel(), a.reshape(18))
        np.testing.assert_allclose(_np(j_sx), j_fd, rtol=1e-6, atol=1e-8)
        # Each foot depends on its own leg's three angles only (vec(3x6): row 3 leg + xyz).
        block = np.abs(_np(j_sx))
        for leg in range(6):
            rows = slice(3 * leg, 3 * leg + 3)
            mask = np.ones(18, bool)
            mask[3 * leg:3 * leg + 3] = False
            assert block[rows][:, mask].max() == 0.0
