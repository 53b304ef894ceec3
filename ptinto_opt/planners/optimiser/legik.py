"""Differentiable closed-form inverse geometry of each leg, as CasADi expressions.

The optimiser's decision variables are the body pose and the feet; the 18 angles are
these expressions of the local feet. The leg constants (V1, edge azimuth, A1 axis sign,
femur and tibia lengths) are read from the loaded Pinocchio model, not from a copy of the
geometry; ``tests/test_legik.py`` checks the expressions against
:func:`ptinto_opt.robot.geometry.angles_from_feet_local`.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ptinto_opt.planners.optimiser.symbolic import rot_rpy
from ptinto_opt.robot.geometry import LEG_NAMES
from ptinto_opt.robot.model import RobotModel


@dataclass(frozen=True)
class LegConstants:
    """Per-leg constants read off the Pinocchio model.

    Attributes:
        v1: V1 in the local frame [m], (6, 3).
        azimuth: edge azimuth [rad], (6,).
        a1_sign: sign of A1 about the body's +z, (6,).
        femur: V1-K [m].
        tibia: K-F [m].
    """

    v1: np.ndarray
    azimuth: np.ndarray
    a1_sign: np.ndarray
    femur: float
    tibia: float


def leg_constants(robot: RobotModel) -> LegConstants:
    m = robot.model
    v1, az, sign = [], [], []
    femur = tibia = 0.0
    for leg in LEG_NAMES:
        j1 = m.getJointId(f"a1_{leg}")
        placement = m.jointPlacements[j1]
        v1.append(np.array(placement.translation))
        rot = np.array(placement.rotation)
        az.append(float(np.arctan2(rot[1, 0], rot[0, 0])))
        joint = m.joints[j1].extract()
        axis = np.asarray(getattr(joint, "axis", [0.0, 0.0, 1.0]), dtype=float)
        sign.append(float(np.sign(axis[2])))
        femur = float(m.jointPlacements[m.getJointId(f"a3_{leg}")].translation[2])
        tibia = float(-m.frames[m.getFrameId(f"foot_{leg}")].placement.translation[2])
    return LegConstants(np.array(v1), np.array(az), np.array(sign), femur, tibia)


class LegInverse:
    """CasADi closed-form inverse geometry: local foot (3,) of leg j -> (A1, A2, A3), and
    -> its knee K."""

    def __init__(self, robot: RobotModel):
        self.k = leg_constants(robot)
        f = ca.SX.sym("f", 3)
        self.functions = [ca.Function(f"ik_{leg}", [f], [self._expr(j, f)])
                          for j, leg in enumerate(LEG_NAMES)]
        self.knees = [ca.Function(f"knee_{leg}", [f], [self._knee(j, f)])
                      for j, leg in enumerate(LEG_NAMES)]

    def _knee(self, j: int, f: ca.SX) -> ca.SX:
        # K lies in the leg plane (the edge and F), femur from V1 and tibia from F, on the
        # side of V1-F towards +z (the branch of the angles); no trigonometry, so its
        # derivatives stay short.
        k = self.k
        d = f - ca.DM(k.v1[j])
        dist2 = ca.sumsqr(d)
        along = (k.femur ** 2 + dist2 - k.tibia ** 2) / (2 * dist2)  # of V1-F, from V1
        # Floored like the angles' clamp: beyond reach (a solver's trial step) the
        # derivatives stay finite.
        across = ca.sqrt(ca.fmax(k.femur ** 2 - along ** 2 * dist2, 1e-12) / dist2)
        u = ca.sqrt(d[0] ** 2 + d[1] ** 2 + 1e-18)
        # (u e_z - w e_r) rotates the in-plane (u, w) of V1-F by +90 deg (e_r = d_xy / u).
        up = ca.vertcat(-d[2] * d[0] / u, -d[2] * d[1] / u, u)
        return ca.DM(k.v1[j]) + along * d + across * up

    def _expr(self, j: int, f: ca.SX) -> ca.SX:
        k = self.k
        d = f - ca.DM(k.v1[j])
        c, s = np.cos(k.azimuth[j]), np.sin(k.azimuth[j])
        radial = c * d[0] + s * d[1]  # along the edge's neutral leg plane
        tangent = -s * d[0] + c * d[1]
        a1 = k.a1_sign[j] * ca.atan2(tangent, radial)
        u = ca.sqrt(radial ** 2 + tangent ** 2)
        w = d[2]
        dist2 = u ** 2 + w ** 2
        l1, l2 = k.femur, k.tibia
        # Clamped so that a solver's trial step out of reach evaluates (Table I keeps the
        # feasible set far from the clamp: cos A3 lies in [0, 0.5]).
        a3 = ca.acos(_clamp((l1 * l1 + l2 * l2 - dist2) / (2 * l1 * l2)))
        alpha = ca.acos(_clamp((l1 * l1 + dist2 - l2 * l2) / (2 * l1 * ca.sqrt(dist2))))
        a2 = ca.atan2(u, w) - alpha
        return ca.vertcat(a1, a2, a3)

    def angles(self, j: int, foot_local: ca.SX | ca.MX) -> ca.SX | ca.MX:
        """(A1, A2, A3) [rad] of leg j from its local foot position [m]."""
        return self.functions[j](foot_local)

    def pose_angles(self, body: ca.SX, attitude: ca.SX, feet: ca.SX) -> tuple[ca.SX, ca.SX]:
        """(B, the 18 angles [rad]) of a body pose (as :func:`pose_local`)."""
        rot, local = pose_local(body, attitude, feet)
        return rot, ca.vertcat(*[self.angles(j, local[:, j]) for j in range(6)])

    def knee(self, j: int, foot_local: ca.SX | ca.MX) -> ca.SX | ca.MX:
        """K [m] of leg j, local, from its local foot position [m] (the angles' branch)."""
        return self.knees[j](foot_local)


def pose_local(body: ca.SX, attitude: ca.SX, feet: ca.SX) -> tuple[ca.SX, ca.SX]:
    """(B, the feet 3x6 in the body frame [m]) of a body pose: centre [m], roll and pitch
    [rad], and yaw where ``attitude`` has a third entry (else 0), with its feet at
    ``feet`` (3x6, world [m])."""
    yaw = attitude[2] if attitude.numel() > 2 else 0.0
    rot = rot_rpy(attitude[0], attitude[1], yaw)
    return rot, ca.mtimes(rot.T, feet - ca.repmat(body, 1, 6))


def _clamp(x: ca.SX, eps: float = 1e-9) -> ca.SX:
    return ca.fmin(ca.fmax(x, -1.0 + eps), 1.0 - eps)
