"""The rest pose against the paper's figures, and the closed form against Pinocchio.

Every figure of the rest pose is measured on the Pinocchio model loaded from the committed
URDF; the expected numbers are the paper's / PTINTO.md section 1's, in cm and degrees.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from ptinto_opt.robot.geometry import (
    LEG_NAMES,
    PTINTO,
    admissible,
    angles_from_feet_local,
    feet_local,
    leg_points_local,
    rest_angles,
)
from ptinto_opt.robot.model import RobotModel, com_local
from ptinto_opt.robot.urdf import URDF_PATH

CM = 0.01
HALF_MM = 0.0005
H_CM = 114.26  # rest height of the body centre (paper)
TABLE_I = np.radians([[-30.0, 60.0, 60.0], [30.0, 90.0, 90.0]])  # min row, max row


@pytest.fixture(scope="module")
def robot() -> RobotModel:
    return RobotModel(URDF_PATH)


def _random_rotation(rng: np.random.Generator) -> np.ndarray:
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    return pin.Quaternion(q[0], q[1], q[2], q[3]).toRotationMatrix()


def _random_angles(rng: np.random.Generator, shape: tuple[int, ...]) -> np.ndarray:
    return rng.uniform(TABLE_I[0], TABLE_I[1], size=shape + (6, 3))


def _angle(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Unsigned angle between vectors along the last axis [rad]."""
    u3 = np.concatenate([u, np.zeros(u.shape[:-1] + (3 - u.shape[-1],))], axis=-1)
    v3 = np.concatenate([v, np.zeros(v.shape[:-1] + (3 - v.shape[-1],))], axis=-1)
    return np.arctan2(np.linalg.norm(np.cross(u3, v3), axis=-1), np.sum(u3 * v3, axis=-1))


class _Measured:
    """Every point of the robot at configuration q, in the world, from Pinocchio only."""

    def __init__(self, robot: RobotModel, q: np.ndarray):
        m, d = robot.model, robot.data
        frames = robot.frames_world(q)  # runs the forward kinematics
        self.frames = frames
        self.body_pos = d.oMi[1].translation.copy()
        self.body_rot = d.oMi[1].rotation.copy()
        self.v1 = np.array([d.oMi[m.getJointId(f"a1_{leg}")].translation
                            for leg in LEG_NAMES])
        up = self.body_rot[:, 2]
        # The body prism: the six vertical edges, from z = -20 cm (V2) to +20 cm.
        self.prism = np.concatenate([frames["v2"], frames["v2"] + 2 * PTINTO.body_half_height
                                     * up])

    def angles(self) -> np.ndarray:
        """(A1, A2, A3) per leg measured from the points, with Table I's meanings."""
        b = self.body_rot
        up = b[:, 2]
        knee, foot, v1 = self.frames["knee"], self.frames["foot"], self.v1
        # A1: signed angle of the leg plane from the radial plane, positive when the
        # foot is ahead (+x of the body) of the neutral plane.
        edge_l = (v1 - self.body_pos) @ b
        plane_l = (knee - v1) @ b
        radial = edge_l[:, :2] / np.linalg.norm(edge_l[:, :2], axis=1)[:, None]
        plane = plane_l[:, :2] / np.linalg.norm(plane_l[:, :2], axis=1)[:, None]
        size = _angle(radial, plane)
        ahead = np.sign(plane[:, 0] - radial[:, 0])
        a1 = ahead * size
        a2 = _angle(np.broadcast_to(up, knee.shape), knee - v1)
        a3 = _angle(v1 - knee, foot - knee)
        return np.stack([a1, a2, a3], axis=1)


@pytest.fixture(scope="module")
def rest(robot) -> _Measured:
    q = robot.configuration(np.array([0.0, 0.0, H_CM * CM]), np.eye(3), rest_angles())
    return _Measured(robot, q)


# --- the rest pose ---------------------------------------------------------------------

def test_rest_angles_are_zero_seventyfive_seventyfive_on_every_leg(rest):
    np.testing.assert_allclose(np.degrees(rest.angles()), np.tile([0.0, 75.0, 75.0], (6, 1)),
                               atol=1e-9)
    np.testing.assert_allclose(np.degrees(rest_angles()), np.tile([0.0, 75.0, 75.0], (6, 1)),
                               atol=1e-12)


def test_rest_feet_are_on_the_ground(rest):
    np.testing.assert_allclose(rest.frames["foot"][:, 2], 0.0, atol=HALF_MM)


def test_rest_body_centre_is_114_26_cm_above_the_feet(rest):
    assert rest.body_pos[2] == pytest.approx(H_CM * CM, abs=1e-12)
    assert rest.body_pos[2] - rest.frames["foot"][:, 2].max() == pytest.approx(
        H_CM * CM, abs=HALF_MM)
    assert PTINTO.body_height == pytest.approx(H_CM * CM, abs=1e-12)


def test_rest_bounding_box_is_168_by_233_by_143_cm(rest):
    pts = np.concatenate([rest.prism, rest.frames["knee"], rest.frames["foot"]])
    size = pts.max(axis=0) - pts.min(axis=0)
    np.testing.assert_allclose(size, np.array([168.0, 233.0, 143.0]) * CM, atol=HALF_MM)
    assert pts[:, 2].min() == pytest.approx(0.0, abs=HALF_MM)


def test_body_prism_is_40_cm_tall_about_the_centre(rest):
    z = rest.prism[:, 2] - rest.body_pos[2]
    np.testing.assert_allclose(np.sort(z), np.repeat([-20.0, 20.0], 6) * CM, atol=1e-12)
    r = np.linalg.norm(rest.prism[:, :2] - rest.body_pos[:2], axis=1)
    np.testing.assert_allclose(r, 48.8852 * CM, atol=1e-9)


def test_rest_knee_at_143_cm_is_the_highest_point(rest):
    np.testing.assert_allclose(rest.frames["knee"][:, 2], 143.0 * CM, atol=HALF_MM)
    others = np.concatenate([rest.prism, rest.v1, rest.frames["foot"], rest.frames["s"],
                             rest.frames["t"], rest.frames["v2"]])
    assert others[:, 2].max() < rest.frames["knee"][:, 2].min() - 1 * CM


def test_rest_tibia_is_vertical_and_femur_rises_15_degrees(rest):
    tibia = rest.frames["foot"] - rest.frames["knee"]
    np.testing.assert_allclose(tibia[:, :2], 0.0, atol=1e-9)
    femur = rest.frames["knee"] - rest.v1
    rise = np.degrees(np.arctan2(femur[:, 2], np.linalg.norm(femur[:, :2], axis=1)))
    np.testing.assert_allclose(rise, 15.0, atol=1e-9)


def test_rest_foot_is_67_6148_cm_outward_from_its_edge(rest):
    edge_xy = rest.frames["v2"][:, :2] - rest.body_pos[:2]
    foot_xy = rest.frames["foot"][:, :2] - rest.body_pos[:2]
    out = foot_xy - edge_xy
    np.testing.assert_allclose(np.linalg.norm(out, axis=1), 67.6148 * CM, atol=HALF_MM)
    outward = edge_xy / np.linalg.norm(edge_xy, axis=1)[:, None]
    np.testing.assert_allclose(np.einsum("ij,ij->i", out, outward), 67.6148 * CM,
                               atol=HALF_MM)


def test_rest_feet_match_the_closed_form(rest):
    np.testing.assert_allclose(rest.frames["foot"] - rest.body_pos,
                               feet_local(rest_angles()), atol=1e-9)


# --- URDF joint values are the paper's angles ------------------------------------------

def test_urdf_joint_values_are_the_angles_a1_a2_a3(robot):
    rng = np.random.default_rng(11)
    for _ in range(30):
        angles = _random_angles(rng, ())
        pos = rng.uniform(-2, 2, size=3)
        q = robot.configuration(pos, _random_rotation(rng), angles)
        np.testing.assert_allclose(_Measured(robot, q).angles(), angles, atol=1e-9)


@pytest.mark.parametrize("leg", range(6))
def test_positive_a1_moves_the_foot_ahead_on_every_leg(leg):
    angles = rest_angles()
    base = feet_local(angles)[leg]
    angles[leg, 0] = np.radians(10.0)
    ahead = feet_local(angles)[leg]
    assert ahead[0] > base[0] + 1 * CM
    assert ahead[2] == pytest.approx(base[2], abs=1e-12)


# --- direct and inverse geometry -------------------------------------------------------

def test_inverse_geometry_inverts_direct_geometry_on_random_admissible_angles():
    rng = np.random.default_rng(2024)
    angles = _random_angles(rng, (5000,))
    feet = feet_local(angles)
    back = angles_from_feet_local(feet)
    assert np.all(np.isfinite(back))
    np.testing.assert_allclose(back, angles, atol=1e-9)
    np.testing.assert_allclose(feet_local(back), feet, atol=1e-9)
    assert admissible(back, tol=1e-9).all()


def test_inverse_geometry_at_the_corners_of_table_one():
    corners = np.array(np.meshgrid(*TABLE_I.T, indexing="ij")).reshape(3, -1).T  # (8, 3)
    angles = np.repeat(corners[:, None, :], 6, axis=1)
    np.testing.assert_allclose(angles_from_feet_local(feet_local(angles)), angles, atol=1e-9)


def test_inverse_geometry_of_an_unreachable_foot_is_nan_and_inadmissible():
    feet = feet_local(rest_angles())
    feet[2] = PTINTO.v1_local[2] + np.array([2.5, 0.0, -0.5])  # 2.55 m > 70 + 143 cm
    feet[4] = PTINTO.v1_local[4] + np.array([0.0, 0.0, 0.01])  # at V1: closer than 73 cm
    angles = angles_from_feet_local(feet)
    assert np.isnan(angles[2]).any()
    assert np.isnan(angles[4]).any()
    ok = admissible(angles)
    assert list(ok) == [True, True, False, True, False, True]


def test_reachable_foot_outside_table_one_is_not_admissible():
    angles = rest_angles()
    angles[1] = np.radians([35.0, 75.0, 75.0])
    back = angles_from_feet_local(feet_local(angles))
    assert np.all(np.isfinite(back))
    assert list(admissible(back)) == [True, False, True, True, True, True]


# --- Pinocchio frames and centre of mass against the closed form -----------------------

def test_pinocchio_frames_agree_with_leg_points_local_for_random_body_poses(robot):
    rng = np.random.default_rng(5)
    kinds = {"foot": "foot", "knee": "knee", "v2": "v2", "s": "s", "t": "t"}
    for _ in range(100):
        angles = _random_angles(rng, ())
        pos = rng.uniform([-3, -3, 0], [3, 3, 2])
        rot = _random_rotation(rng)
        world = robot.frames_world(robot.configuration(pos, rot, angles))
        local = leg_points_local(angles)
        for kind, attr in kinds.items():
            expected = pos + getattr(local, attr) @ rot.T
            np.testing.assert_allclose(world[kind], expected, atol=1e-9,
                                       err_msg=f"frame {kind}")


def test_actuator_lengths_are_distances_between_pinocchio_frames(robot):
    rng = np.random.default_rng(8)
    angles = _random_angles(rng, ())
    world = robot.frames_world(robot.configuration(np.zeros(3), np.eye(3), angles))
    pts = leg_points_local(angles)
    np.testing.assert_allclose(pts.hip_actuator,
                               np.linalg.norm(world["knee"] - world["v2"], axis=1), atol=1e-9)
    np.testing.assert_allclose(pts.knee_actuator,
                               np.linalg.norm(world["t"] - world["s"], axis=1), atol=1e-9)


def test_com_local_agrees_with_pinocchio_center_of_mass(robot):
    rng = np.random.default_rng(9)
    for _ in range(50):
        angles = _random_angles(rng, ())
        pos = rng.uniform(-2, 2, size=3)
        rot = _random_rotation(rng)
        q = robot.configuration(pos, rot, angles)
        com = np.asarray(pin.centerOfMass(robot.model, robot.data, q))
        np.testing.assert_allclose(pos + rot @ com_local(angles), com, atol=1e-9)
        np.testing.assert_allclose(robot.com_world(q), com, atol=1e-12)


def test_rest_centre_of_mass_is_on_the_body_axis_below_the_centre():
    com = com_local(rest_angles())
    np.testing.assert_allclose(com[:2], 0.0, atol=1e-12)
    assert com[2] < 0.0  # the legs hang below the body centre
