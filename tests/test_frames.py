"""ptinto_opt.robot.frames against Pinocchio (rpy, quaternions, SE3, exp/log) and CasADi's
rot_rpy."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest

from ptinto_opt.planners.optimiser import symbolic
from ptinto_opt.robot.frames import (
    axis_angle_rot,
    heading,
    quat_from_rot,
    rot_from_quat,
    rot_rpy,
    rot_x,
    rot_y,
    rot_z,
    rotation_angle,
    rpy_from_rot,
    to_local,
    to_world,
)

TOL = 1e-9
RNG_SEED = 20240


def _angles(n: int, seed: int = RNG_SEED) -> np.ndarray:
    """Random (roll, pitch, yaw), pitch inside (-pi/2, pi/2) where rpy is unique, (n, 3)."""
    rng = np.random.default_rng(seed)
    return np.column_stack([rng.uniform(-np.pi, np.pi, n), rng.uniform(-1.5, 1.5, n),
                            rng.uniform(-np.pi, np.pi, n)])


def _rotations(n: int, seed: int = RNG_SEED) -> np.ndarray:
    rng = np.random.default_rng(seed)
    q = rng.normal(size=(n, 4))
    return np.array([pin.Quaternion(*(v / np.linalg.norm(v))).toRotationMatrix() for v in q])


# --- roll, pitch, yaw ------------------------------------------------------------------

def test_rot_rpy_is_pinocchios_rpy_to_matrix():
    rpy = _angles(300)
    expected = np.array([pin.rpy.rpyToMatrix(*a) for a in rpy])
    np.testing.assert_allclose(rot_rpy(*rpy.T), expected, rtol=0, atol=TOL)
    for a, e in zip(rpy[:50], expected, strict=False):  # one pose at a time
        np.testing.assert_allclose(rot_rpy(*a), e, rtol=0, atol=TOL)
    np.testing.assert_allclose(rot_rpy(*rpy[:, :2].T),
                               [pin.rpy.rpyToMatrix(r, p, 0.0) for r, p in rpy[:, :2]],
                               rtol=0, atol=TOL)


def test_rot_rpy_is_the_casadi_rot_rpy_of_the_optimiser():
    rpy = _angles(200, seed=1)
    r, p, y = ca.SX.sym("r"), ca.SX.sym("p"), ca.SX.sym("y")
    f = ca.Function("rot_rpy", [r, p, y], [symbolic.rot_rpy(r, p, y)])
    for a in rpy:
        np.testing.assert_allclose(rot_rpy(*a), np.array(f(*a)), rtol=0, atol=TOL)
    ours = rot_rpy(*rpy.T)
    theirs = np.array([np.array(f(*a)) for a in rpy])
    np.testing.assert_allclose(ours, theirs, rtol=0, atol=TOL)


def test_rot_rpy_broadcasts_and_composes_the_elementary_rotations():
    rpy = _angles(100, seed=2)
    np.testing.assert_allclose(rot_rpy(*rpy.T),
                               rot_z(rpy[:, 2]) @ rot_y(rpy[:, 1]) @ rot_x(rpy[:, 0]),
                               rtol=0, atol=TOL)
    assert rot_rpy(rpy[:, 0], 0.1).shape == (100, 3, 3)
    assert rot_rpy(0.1, 0.2).shape == (3, 3)


@pytest.mark.parametrize("rot, axis", [(rot_x, 0), (rot_y, 1), (rot_z, 2)])
def test_elementary_rotations_are_right_handed_turns_about_their_axis(rot, axis):
    angles = _angles(50, seed=3)[:, 0]
    unit = np.eye(3)[axis]
    np.testing.assert_allclose(rot(angles), [pin.exp3(a * unit) for a in angles],
                               rtol=0, atol=TOL)
    np.testing.assert_allclose(rot(angles), axis_angle_rot(unit, angles), rtol=0, atol=TOL)


def test_rpy_from_rot_is_pinocchios_matrix_to_rpy():
    rots = _rotations(300, seed=4)
    expected = np.array([pin.rpy.matrixToRpy(r) for r in rots])
    np.testing.assert_allclose(rpy_from_rot(rots), expected, rtol=0, atol=TOL)
    rpy = _angles(300, seed=5)
    np.testing.assert_allclose(rpy_from_rot(rot_rpy(*rpy.T)), rpy, rtol=0, atol=TOL)


@pytest.mark.parametrize("pitch", [np.pi / 2, -np.pi / 2])
def test_rpy_from_rot_at_gimbal_lock_gives_the_same_rotation(pitch):
    for roll, yaw in _angles(20, seed=6)[:, [0, 2]]:
        r = rot_rpy(roll, pitch, yaw)
        rpy = rpy_from_rot(r)
        assert rpy[0] == 0.0
        np.testing.assert_allclose(rot_rpy(*rpy), r, rtol=0, atol=TOL)


def test_heading_is_the_yaw_of_lx_horizontal_projection():
    rpy = _angles(300, seed=7)
    rots = rot_rpy(*rpy.T)
    lx = rots[:, :, 0]
    np.testing.assert_allclose(heading(rots), np.arctan2(lx[:, 1], lx[:, 0]), rtol=0, atol=TOL)
    # With the pitch inside (-pi/2, pi/2) Lx's projection points along the yaw.
    np.testing.assert_allclose(heading(rots), rpy[:, 2], rtol=0, atol=TOL)
    assert heading(rot_z(np.pi)) == np.pi  # in (-pi, pi]
    assert heading(np.diag([-1.0, -1.0, 1.0]) + np.array([[0, 0, 0], [-0.0, 0, 0], [0, 0, 0]])
                   ) == np.pi


# --- quaternions -----------------------------------------------------------------------

def test_quaternions_are_pinocchios():
    rots = _rotations(300, seed=8)
    q = quat_from_rot(rots)
    assert np.all(q[:, 0] >= 0)
    expected = np.array([pin.Quaternion(r).coeffs() for r in rots])[:, [3, 0, 1, 2]]
    expected *= np.sign(expected[:, :1])
    np.testing.assert_allclose(q, expected, rtol=0, atol=TOL)
    np.testing.assert_allclose(rot_from_quat(q), rots, rtol=0, atol=TOL)
    np.testing.assert_allclose(rot_from_quat(q), [pin.Quaternion(*v).toRotationMatrix()
                                                  for v in q], rtol=0, atol=TOL)
    np.testing.assert_allclose(rot_from_quat(3.0 * q), rots, rtol=0, atol=TOL)  # normalised


@pytest.mark.parametrize("axis", [(1, 0, 0), (0, 1, 0), (0, 0, 1), (1, 1, 0), (1, -2, 3)])
def test_half_turns_round_trip(axis):
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    r = axis_angle_rot(axis, np.pi)  # trace -1: the branches without a large w
    np.testing.assert_allclose(rot_from_quat(quat_from_rot(r)), r, atol=1e-12)
    assert rotation_angle(r) == pytest.approx(np.pi)


def test_quaternion_of_a_turn_about_z_is_the_half_angle_formula():
    r = axis_angle_rot(np.array([0.0, 0.0, 1.0]), np.radians(30.0))
    c, s = np.cos(np.radians(15.0)), np.sin(np.radians(15.0))
    np.testing.assert_allclose(quat_from_rot(r), [c, 0.0, 0.0, s], atol=1e-12)
    assert quat_from_rot(np.stack([r, r.T])[None]).shape == (1, 2, 4)


# --- axis-angle and rotation angles ----------------------------------------------------

def test_axis_angle_rot_and_rotation_angle_are_pinocchios_exp_and_log():
    rng = np.random.default_rng(9)
    axes = rng.normal(size=(200, 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    angles = rng.uniform(0.0, np.pi - 1e-3, 200)
    rots = np.array([axis_angle_rot(k, a) for k, a in zip(axes, angles, strict=True)])
    np.testing.assert_allclose(rots, [pin.exp3(a * k) for k, a in zip(axes, angles,
                                                                       strict=True)],
                               rtol=0, atol=TOL)
    np.testing.assert_allclose(rotation_angle(rots), angles, rtol=0, atol=1e-7)
    np.testing.assert_allclose(axis_angle_rot(axes[0], angles[:5]),
                               [pin.exp3(a * axes[0]) for a in angles[:5]], rtol=0, atol=TOL)


def test_rotation_angle_between_two_rotations_is_the_angle_of_the_relative_one():
    a, b = _rotations(200, seed=10), _rotations(200, seed=11)
    expected = [np.linalg.norm(pin.log3(x.T @ y)) for x, y in zip(a, b, strict=True)]
    np.testing.assert_allclose(rotation_angle(a, b), expected, rtol=0, atol=1e-7)
    np.testing.assert_allclose(rotation_angle(a, b), rotation_angle(np.swapaxes(a, 1, 2) @ b),
                               rtol=0, atol=1e-12)


# --- local and world frames ------------------------------------------------------------

def test_to_world_is_pinocchios_se3_action_and_to_local_its_inverse():
    rng = np.random.default_rng(12)
    n = 50
    rots = _rotations(n, seed=13)
    origins = rng.uniform(-5, 5, (n, 3))
    local = rng.uniform(-2, 2, (n, 6, 3))
    expected = np.array([[pin.SE3(r, o).act(p) for p in pts]
                         for r, o, pts in zip(rots, origins, local, strict=True)])
    world = to_world(origins, rots, local)  # (N, 3) bodies, (N, 3, 3) B, (N, 6, 3) points
    np.testing.assert_allclose(world, expected, rtol=0, atol=TOL)
    np.testing.assert_allclose(to_local(origins, rots, world), local, rtol=0, atol=TOL)
    np.testing.assert_allclose(to_world(origins, rots, local[:, 0]), expected[:, 0],
                               rtol=0, atol=TOL)
    # One pose, many points; many poses, shared points; directions without an origin.
    np.testing.assert_allclose(to_world(origins[0], rots[0], local[0]), expected[0],
                               rtol=0, atol=TOL)
    shared = to_world(origins, rots, local[:1])
    np.testing.assert_allclose(shared[3], [pin.SE3(rots[3], origins[3]).act(p)
                                           for p in local[0]], rtol=0, atol=TOL)
    np.testing.assert_allclose(to_world(None, rots, local), world - origins[:, None],
                               rtol=0, atol=1e-12)
    np.testing.assert_allclose(to_local(None, rots[0], rots[0][:, 2]), [0.0, 0.0, 1.0],
                               rtol=0, atol=1e-12)
    assert to_local(np.zeros((0, 3)), np.zeros((0, 3, 3)), np.zeros((0, 6, 3))).shape == (0, 6, 3)
