"""PTinto's reconstructed geometry (PTINTO.md section 1) and closed-form leg geometry.

This module is the one place where the robot's numbers live. The URDF is generated from
:data:`PTINTO` (see :mod:`ptinto_opt.robot.urdf`); every other module reads the loaded model or
these records, never a copy of the numbers.

Units are SI: metres, radians, kilograms. Arrays of angles have shape ``(..., 6, 3)``
(leg, [A1, A2, A3]); arrays of points ``(..., 6, 3)`` (leg, xyz).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from math import cos, radians

import numpy as np

CM = 0.01  # [m] one centimetre
DEG = np.pi / 180.0  # [rad] one degree
STEP = 0.01  # [m] the paper's Step: one elementary linear move of the step motors
DEG_STEP = DEG  # [rad] the paper's Deg: one elementary turn

LEG_NAMES = ("1", "2", "3", "4", "5", "6")
TRIPODS = ((0, 2, 4), (1, 3, 5))  # {1,3,5} and {2,4,6}, 0-based


@dataclass(frozen=True)
class RobotGeometry:
    """Every number of PTINTO.md section 1, in SI units.

    Attributes:
        body_height: Rest height H of the body centre above the feet [m].
        body_half_height: Half the body prism's height [m].
        edge_radius: Radius R of the circle holding the leg edges [m].
        edge_azimuths: Azimuth of each leg's edge from +x, counter-clockwise [rad].
        v1_z: Height of V1 on the edge about the body centre [m].
        v2_z: Height of V2 on the edge about the body centre [m].
        femur: Length V1-K [m].
        tibia: Length K-F [m].
        foot_half_width: Half the side of the square footprint [m].
        s_from_knee: Distance K-S along the femur [m].
        t_from_knee: Distance K-T along the tibia [m].
        angle_min: Table I minima of (A1, A2, A3) [rad].
        angle_max: Table I maxima of (A1, A2, A3) [rad].
        body_mass: [kg], at the body centre.
        femur_mass: [kg], uniform along the femur.
        tibia_mass: [kg], uniform along the tibia.
    """

    body_height: float = 114.26 * CM
    body_half_height: float = 20.0 * CM
    edge_radius: float = 48.8852 * CM
    edge_azimuths: tuple[float, ...] = tuple(
        radians(a) for a in (43.8604, 90.0, 136.1396, -136.1396, -90.0, -43.8604)
    )
    v1_z: float = (143.0 - 114.26 - 70.0 * cos(radians(75.0))) * CM
    v2_z: float = -20.0 * CM
    femur: float = 70.0 * CM
    tibia: float = 143.0 * CM
    foot_half_width: float = 2.0 * CM
    s_from_knee: float = 25.0 * CM
    t_from_knee: float = 40.0 * CM
    angle_min: tuple[float, float, float] = (radians(-30.0), radians(60.0), radians(60.0))
    angle_max: tuple[float, float, float] = (radians(30.0), radians(90.0), radians(90.0))
    body_mass: float = 150.0
    femur_mass: float = 8.0
    tibia_mass: float = 6.0
    rest_angles: tuple[float, float, float] = field(
        default=(0.0, radians(75.0), radians(75.0))
    )

    # Computed once per geometry (read-only): the checker and the re-sampling read them
    # for every pace.
    @cached_property
    def a1_sign(self) -> np.ndarray:
        """Sign of the A1 rotation about the body's +z per leg: -1 left, +1 right.

        A1 is positive when the foot moves ahead (+x): clockwise seen from above for the
        left legs (1-3), counter-clockwise for the right legs (4-6).
        """
        return _frozen(np.array([-1.0 if np.sin(a) > 0 else 1.0
                                 for a in self.edge_azimuths]))

    @cached_property
    def v1_local(self) -> np.ndarray:
        """V1 of each leg in the local (body) frame, shape (6, 3) [m]."""
        az = np.asarray(self.edge_azimuths)
        r = self.edge_radius
        return _frozen(np.stack([r * np.cos(az), r * np.sin(az), np.full(6, self.v1_z)],
                                axis=1))

    @cached_property
    def v2_local(self) -> np.ndarray:
        """V2 of each leg in the local (body) frame, shape (6, 3) [m]."""
        v = self.v1_local.copy()
        v[:, 2] = self.v2_z
        return _frozen(v)

    @property
    def mid_angles(self) -> np.ndarray:
        """Mid-range of (A1, A2, A3) [rad], shape (3,)."""
        return 0.5 * (np.asarray(self.angle_min) + np.asarray(self.angle_max))

    @property
    def half_range(self) -> np.ndarray:
        """Half the Table I range of (A1, A2, A3) [rad], shape (3,)."""
        return 0.5 * (np.asarray(self.angle_max) - np.asarray(self.angle_min))

    @property
    def total_mass(self) -> float:
        return self.body_mass + 6 * (self.femur_mass + self.tibia_mass)


def _frozen(a: np.ndarray) -> np.ndarray:
    a.flags.writeable = False
    return a


PTINTO = RobotGeometry()


@dataclass(frozen=True)
class LegPoints:
    """Every named point of the six legs, each shape (..., 6, 3) [m]: in the local frame
    from :func:`leg_points_local` (the views hold them moved to the world)."""

    v1: np.ndarray
    v2: np.ndarray
    knee: np.ndarray
    s: np.ndarray
    t: np.ndarray
    foot: np.ndarray

    @property
    def hip_actuator(self) -> np.ndarray:
        """Length V2-K per leg, shape (..., 6) [m]."""
        return np.linalg.norm(self.knee - self.v2, axis=-1)

    @property
    def knee_actuator(self) -> np.ndarray:
        """Length S-T per leg, shape (..., 6) [m]."""
        return np.linalg.norm(self.t - self.s, axis=-1)

    def mass_moment(self, femur_mass: float, tibia_mass: float) -> np.ndarray:
        """Sum over the six legs of mass times centre of the femur and the tibia (uniform,
        so at their middles), shape (..., 3) [kg m]."""
        legs = femur_mass * 0.5 * (self.v1 + self.knee) + tibia_mass * 0.5 * (
            self.knee + self.foot)
        return legs.sum(axis=-2)


def _plane_axes(geo: RobotGeometry, a1: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Outward unit vector u of each leg plane, and the shared up vector w (local)."""
    psi = np.asarray(geo.edge_azimuths) + geo.a1_sign * a1
    u = np.stack([np.cos(psi), np.sin(psi), np.zeros_like(psi)], axis=-1)
    w = np.zeros_like(u)
    w[..., 2] = 1.0
    return u, w


def leg_points_local(angles: np.ndarray, geo: RobotGeometry = PTINTO) -> LegPoints:
    """Direct geometry: all leg points in the local frame from the angles.

    Args:
        angles: (A1, A2, A3) per leg [rad], shape (..., 6, 3).
    """
    angles = np.asarray(angles, dtype=float)
    a1, a2, a3 = angles[..., 0], angles[..., 1], angles[..., 2]
    u, w = _plane_axes(geo, a1)
    femur_dir = np.sin(a2)[..., None] * u + np.cos(a2)[..., None] * w
    tibia_dir = np.sin(a3 - a2)[..., None] * u - np.cos(a3 - a2)[..., None] * w
    v1 = np.broadcast_to(geo.v1_local, u.shape)
    v2 = np.broadcast_to(geo.v2_local, u.shape)
    knee = v1 + geo.femur * femur_dir
    return LegPoints(
        v1=v1,
        v2=v2,
        knee=knee,
        s=knee - geo.s_from_knee * femur_dir,
        t=knee + geo.t_from_knee * tibia_dir,
        foot=knee + geo.tibia * tibia_dir,
    )


def feet_local(angles: np.ndarray, geo: RobotGeometry = PTINTO) -> np.ndarray:
    """Direct geometry of the feet only: local foot centres F, shape (..., 6, 3) [m]."""
    return leg_points_local(angles, geo).foot


def angles_from_feet_local(feet: np.ndarray, geo: RobotGeometry = PTINTO) -> np.ndarray:
    """Closed-form inverse geometry: (A1, A2, A3) per leg from local foot positions.

    The solution returned is the one with the knee above the V1-F line (the only one
    that can lie inside Table I). Feet out of the leg's geometric reach give NaN angles
    ("unreachable"); reachable feet give angles that may still lie outside Table I (use
    :func:`admissible`).

    Args:
        feet: local foot centres [m], shape (..., 6, 3).

    Returns:
        angles [rad], shape (..., 6, 3).
    """
    feet = np.asarray(feet, dtype=float)
    d = feet - geo.v1_local
    r_h = np.hypot(d[..., 0], d[..., 1])
    psi = np.arctan2(d[..., 1], d[..., 0])
    a1 = _wrap(geo.a1_sign * (psi - np.asarray(geo.edge_azimuths)))
    # A foot slightly inboard of its edge (possible near A2=90, A3=60) has u < 0.
    flip = np.abs(a1) > np.pi / 2
    a1 = np.where(flip, _wrap(a1 + np.pi), a1)
    u = np.where(flip, -r_h, r_h)
    w = d[..., 2]
    dist2 = u * u + w * w
    dist = np.sqrt(dist2)
    l1, l2 = geo.femur, geo.tibia
    with np.errstate(invalid="ignore", divide="ignore"):
        a3 = np.arccos((l1 * l1 + l2 * l2 - dist2) / (2 * l1 * l2))
        gamma = np.mod(np.arctan2(u, w), 2 * np.pi)
        alpha = np.arccos((l1 * l1 + dist2 - l2 * l2) / (2 * l1 * dist))
    a2 = gamma - alpha
    return np.stack([a1, a2, a3], axis=-1)


def admissible(angles: np.ndarray, geo: RobotGeometry = PTINTO, margin: float = 0.0,
               tol: float = 1e-12) -> np.ndarray:
    """Whether each leg's angles lie inside Table I (shrunk by ``margin`` [rad]).

    Returns a boolean array of shape (..., 6); NaN (unreachable) is inadmissible.
    """
    angles = np.asarray(angles, dtype=float)
    lo = np.asarray(geo.angle_min) + margin - tol
    hi = np.asarray(geo.angle_max) - margin + tol
    inside = (angles >= lo) & (angles <= hi)
    return np.all(inside, axis=-1)


def rest_angles(geo: RobotGeometry = PTINTO) -> np.ndarray:
    """The rest pose's angles (0, 75, 75 deg) on every leg, shape (6, 3) [rad]."""
    return np.tile(np.asarray(geo.rest_angles), (6, 1))


def _wrap(a: np.ndarray) -> np.ndarray:
    return (a + np.pi) % (2 * np.pi) - np.pi
