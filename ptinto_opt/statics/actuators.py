"""Leg loads by virtual work (PTINTO.md section 8): the A1 motor torque and the hip and
knee actuator forces that hold each leg against its foot's ground force and the femur's
and tibia's weights, the body held fixed.

The formulas are the one place these loads are written. :func:`joint_loads`,
:func:`hip_length` and :func:`knee_length` use only elementwise arithmetic and ``xp``'s
sin, cos and sqrt, so they run on numpy arrays and on CasADi symbols alike (``xp=casadi``)
for a planner that bounds or minimises the forces.
"""

from __future__ import annotations

from types import ModuleType

import numpy as np

from ptinto_opt.robot.geometry import PTINTO, RobotGeometry
from ptinto_opt.statics.loads import DEFAULT_LOADS, Loads

Vec = tuple  # three local components (x, y, z), each an array or a CasADi scalar


def hip_length(a2, geo: RobotGeometry = PTINTO, xp: ModuleType = np):
    """|V2 - K| from A2 [m] (V2 lies d = v1_z - v2_z below V1 on the edge)."""
    d, l1 = geo.v1_z - geo.v2_z, geo.femur
    return xp.sqrt(l1 * l1 + d * d + 2.0 * l1 * d * xp.cos(a2))


def knee_length(a3, geo: RobotGeometry = PTINTO, xp: ModuleType = np):
    """|S - T| from A3 [m] (S on the femur, T on the tibia, A3 the angle between)."""
    s, t = geo.s_from_knee, geo.t_from_knee
    return xp.sqrt(s * s + t * t - 2.0 * s * t * xp.cos(a3))


def hip_arm(a2, geo: RobotGeometry = PTINTO, xp: ModuleType = np):
    """d|V2 - K| / dA2 [m/rad] (negative: a larger A2 lowers the knee towards V2)."""
    d, l1 = geo.v1_z - geo.v2_z, geo.femur
    return -l1 * d * xp.sin(a2) / hip_length(a2, geo, xp)


def knee_arm(a3, geo: RobotGeometry = PTINTO, xp: ModuleType = np):
    """d|S - T| / dA3 [m/rad] (positive)."""
    s, t = geo.s_from_knee, geo.t_from_knee
    return s * t * xp.sin(a3) / knee_length(a3, geo, xp)


def joint_loads(a1, a2, a3, azimuth: float, a1_sign: float, foot: Vec, femur: Vec,
                tibia: Vec, geo: RobotGeometry = PTINTO, xp: ModuleType = np):
    """(tau_1 [N m], F_hip [N], F_knee [N]) of one leg (or of arrays of legs).

    ``foot``: the ground force on the foot, ``femur`` and ``tibia``: their weights, each as
    local (x, y, z) components [N]. A point of the leg plane is V1 + a u + b w (u outward
    at psi = azimuth + a1_sign A1, w up); dp/dA1 = a1_sign a v (v = u turned +90 deg about
    w), A2 turns the femur and tibia rigidly about V1 ((a, b) -> (b, -a)), A3 the tibia
    about K ((a, b) - K -> (-(b - b_K), a - a_K)). The actuator balances the loads:
    tau_1 = -Q1, F = -Q_k / (dl / dA_k), Q_k = sum of loads . dp/dA_k.
    """
    psi = azimuth + a1_sign * a1
    cu, su = xp.cos(psi), xp.sin(psi)

    def uvw(load: Vec):
        x, y, z = load
        return x * cu + y * su, -x * su + y * cu, z

    ak, bk = geo.femur * xp.sin(a2), geo.femur * xp.cos(a2)
    ta, tb = geo.tibia * xp.sin(a3 - a2), -geo.tibia * xp.cos(a3 - a2)
    fu, fv, fw = uvw(foot)
    mu_, mv, mw = uvw(femur)
    tu, tv, tw = uvw(tibia)
    # (a, b) of the foot F, the femur's middle and the tibia's middle.
    af, bf = ak + ta, bk + tb
    am, bm = 0.5 * ak, 0.5 * bk
    at, bt = ak + 0.5 * ta, bk + 0.5 * tb
    q1 = a1_sign * (af * fv + am * mv + at * tv)
    q2 = (bf * fu - af * fw) + (bm * mu_ - am * mw) + (bt * tu - at * tw)
    q3 = (-tb * fu + ta * fw) + 0.5 * (-tb * tu + ta * tw)
    return -q1, -q2 / hip_arm(a2, geo, xp), -q3 / knee_arm(a3, geo, xp)


def actuator_loads(angles: np.ndarray, body_rot: np.ndarray, forces: np.ndarray,
                   loads: Loads = DEFAULT_LOADS, geo: RobotGeometry = PTINTO
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """tau_a1 [N m], F_hip [N], F_knee [N] of every leg of every state, (n, 6) each.

    ``angles`` (n, 6, 3) [rad], ``body_rot`` B (n, 3, 3), ``forces`` the ground forces on
    the feet in the world (n, 6, 3) [N] (zero on unsupported feet).
    """
    rot = body_rot[:, None]  # (n, 1, 3, 3)
    foot = tuple(rot[..., 0, k] * forces[..., 0] + rot[..., 1, k] * forces[..., 1]
                 + rot[..., 2, k] * forces[..., 2] for k in range(3))  # B^T f per leg
    down = -loads.g * rot[..., 2, :]  # B^T (0, 0, -g): gravity per kg, local (n, 1, 3)
    femur = tuple(loads.femur_mass * down[..., k] for k in range(3))
    tibia = tuple(loads.tibia_mass * down[..., k] for k in range(3))
    return joint_loads(angles[..., 0], angles[..., 1], angles[..., 2],
                       np.asarray(geo.edge_azimuths), geo.a1_sign, foot, femur, tibia, geo)
