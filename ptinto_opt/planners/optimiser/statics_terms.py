"""PTINTO.md section 8 inside a pace NLP: one pose's centre of mass with the payload, the
closed-form foot forces of its support and the actuator loads they give, as one CasADi
function per support set. The leg loads are :func:`ptinto_opt.statics.actuators.joint_loads`
itself, on CasADi symbols; the forces are the closed form of
:func:`ptinto_opt.statics.forces.closed_form` (the QP's optimum where no inequality is
active; the dense certification checks the QP's forces)."""

from __future__ import annotations

from collections.abc import Callable

import casadi as ca

from ptinto_opt.planners.optimiser.legik import LegInverse
from ptinto_opt.planners.optimiser.solvers import NLPBuilder
from ptinto_opt.planners.optimiser.symbolic import SymbolicKinematics
from ptinto_opt.planners.optimiser.variables import PAYLOAD, Param
from ptinto_opt.robot.geometry import PTINTO, RobotGeometry
from ptinto_opt.statics.actuators import hip_length, joint_loads, knee_length
from ptinto_opt.statics.loads import GRAVITY

Margins = Callable[[ca.SX, ca.SX], ca.SX]  # (point 2, polygon 2xk) -> signed distances
PAYLOAD_SIZE = 4  # the payload parameter: mass [kg], then its local point [m]
WORK_EPS = 1e-3  # the work's absolute values (of N, N m, m, rad) are smoothed within this


def closed_form_forces(feet: list[ca.SX], com: ca.SX, weight: ca.SX) -> list[ca.SX]:
    """The minimum-norm equilibrium forces [N] on the supported ``feet`` (world points)
    holding ``weight`` [N] at ``com``: with e_j the feet from their centroid G,
    f_j = (0, 0, W / k) + lam x e_j, J lam = (C - G) x (0, 0, W), J = sum |e_j|^2 I - e_j e_j^T."""
    k = len(feet)
    g = sum(feet[1:], feet[0]) / k
    e = [f - g for f in feet]
    j = sum((ca.dot(v, v) * ca.SX.eye(3) - ca.mtimes(v, v.T) for v in e[1:]),
            ca.dot(e[0], e[0]) * ca.SX.eye(3) - ca.mtimes(e[0], e[0].T))
    tau = ca.vertcat(weight * (com[1] - g[1]), -weight * (com[0] - g[0]), 0.0)
    lam = ca.mtimes(_inverse3(j), tau)
    return [ca.vertcat(0.0, 0.0, weight / k) + ca.cross(lam, v) for v in e]


def _inverse3(m: ca.SX) -> ca.SX:
    """The inverse of a 3x3 matrix by its adjugate (code generation keeps it explicit)."""
    c = [[m[(i + 1) % 3, (j + 1) % 3] * m[(i + 2) % 3, (j + 2) % 3]
          - m[(i + 1) % 3, (j + 2) % 3] * m[(i + 2) % 3, (j + 1) % 3]
          for j in range(3)] for i in range(3)]
    det = m[0, 0] * c[0][0] + m[0, 1] * c[0][1] + m[0, 2] * c[0][2]
    return ca.vertcat(*[ca.horzcat(*[c[j][i] for j in range(3)]) for i in range(3)]) / det


def pose_loads_function(kin: SymbolicKinematics, ik: LegInverse, supported: tuple[int, ...],
                        margins: Margins, geo: RobotGeometry = PTINTO, heading: bool = False,
                        corners: int = 3) -> ca.Function:
    """(body 3, roll-pitch 2 (and yaw: 3, with a ``heading``), feet 3x6 world, support 2xk
    world (k = ``corners``: the polygon the CoM keeps inside), payload 4) -> (18 angles
    [rad], k stability margins of the CoM with the payload [m], A1 torques 6 [N m], hip
    forces 6 [N], knee forces 6 [N]) of one pose standing on the legs ``supported``."""
    body, rp = ca.SX.sym("body", 3), ca.SX.sym("rp", 2 + heading)
    feet, support = ca.SX.sym("feet", 3, 6), ca.SX.sym("support", 2, corners)
    payload = ca.SX.sym("payload", PAYLOAD_SIZE)
    rot, ang = ik.pose_angles(body, rp, feet)
    mass = kin.total_mass + payload[0]
    com = body + ca.mtimes(rot, kin.total_mass * kin.com_local(ang)
                           + payload[0] * payload[1:]) / mass
    forces = closed_form_forces([feet[:, j] for j in supported], com, mass * GRAVITY)
    down = -GRAVITY * rot[2, :].T  # B^T (0, 0, -g): gravity per kg in the local frame
    out = []
    for j in range(6):
        f = ca.mtimes(rot.T, forces[supported.index(j)]) if j in supported else ca.SX.zeros(3)
        a = ang[3 * j:3 * j + 3]
        out.append(joint_loads(a[0], a[1], a[2], float(geo.edge_azimuths[j]),
                               float(geo.a1_sign[j]), (f[0], f[1], f[2]),
                               tuple(geo.femur_mass * down[i] for i in range(3)),
                               tuple(geo.tibia_mass * down[i] for i in range(3)), geo, ca))
    tau, hip, knee = (ca.vertcat(*[o[i] for o in out]) for i in range(3))
    name = f"pose_loads_{''.join(str(j) for j in supported)}"
    return ca.Function(name if corners == 3 else f"{name}_{corners}",
                       [body, rp, feet, support, payload],
                       [ang, margins(com[:2], support), tau, hip, knee])


def smooth_abs(x: ca.SX, eps: float) -> ca.SX:
    """|x| smoothed within ``eps`` of 0 (never above |x|)."""
    return ca.sqrt(x * x + eps * eps) - eps


def work_between(a: tuple, b: tuple, eps: float, geo: RobotGeometry = PTINTO) -> ca.SX:
    """Section 8's actuator work [J] between two samples, each (angles 18, tau 6, hip 6,
    knee 6), as the mean of the two |load|s times |travel| of every A1 motor and linear
    actuator, smoothed: at least |mean load x travel| (section 8's step work), so a load
    that changes sign between samples cannot hide the work done on either side."""
    def part(la, lb, travel):
        return 0.5 * (smooth_abs(la, eps) + smooth_abs(lb, eps)) * smooth_abs(travel, eps)

    total = 0.0
    for j in range(6):
        a1, a2, a3 = (a[0][3 * j + i] for i in range(3))
        b1, b2, b3 = (b[0][3 * j + i] for i in range(3))
        total += part(a[1][j], b[1][j], b1 - a1)
        total += part(a[2][j], b[2][j], hip_length(b2, geo, ca) - hip_length(a2, geo, ca))
        total += part(a[3][j], b[3][j], knee_length(b3, geo, ca) - knee_length(a3, geo, ca))
    return total


class PaceStatics:
    """The statics variant's part of a pace NLP: the payload parameter ``load/payload``,
    one loads function per support set, and the pace's samples in order with their loads
    (the look-ahead's left out), whose actuator work :meth:`work` sums."""

    def __init__(self, nlp: NLPBuilder, kin: SymbolicKinematics, ik: LegInverse,
                 margins: Margins, heading: bool = False):
        self.kin, self.ik, self.margins = kin, ik, margins
        self.heading = heading
        self.payload = nlp.parameter("load/payload", PAYLOAD_SIZE,
                                     Param(PAYLOAD, lambda s: s.payload, exact=True))
        self.log: list[tuple[ca.SX, ...]] = []
        self._functions: dict[tuple[tuple[int, ...], int], ca.Function] = {}

    def sample(self, body: ca.SX, rp: ca.SX, feet: ca.SX, support: ca.SX,
               supported: tuple[int, ...], look: bool) -> tuple[ca.SX, ca.SX, ca.SX]:
        """(angles, stability margins, hip and knee forces (12)) of one sample standing
        on the legs ``supported``, the CoM kept inside the polygon ``support`` (2xk
        world); logged for the work unless ``look``."""
        key = (supported, support.shape[1])
        if key not in self._functions:
            self._functions[key] = pose_loads_function(
                self.kin, self.ik, supported, self.margins, heading=self.heading,
                corners=key[1])
        ang, margins, tau, hip, knee = self._functions[key](body, rp, feet, support,
                                                            self.payload)
        if not look:
            self.log.append((ang, tau, hip, knee))
        return ang, margins, ca.vertcat(hip, knee)

    def work(self) -> ca.SX:
        """The pace's actuator work [J] over its logged samples in order (smoothed)."""
        pairs = zip(self.log, self.log[1:], strict=False)
        return sum((work_between(a, b, WORK_EPS) for a, b in pairs), 0.0)
