"""The checks of PTINTO.md section 8 on recorded statics columns, with its tolerances:
equilibrium, f_z >= 0 and friction, no force on unsupported feet, the actuator loads from
the recorded angles and forces, and the run's work. The checker
(:mod:`ptinto_opt.verify.checker`) lists them after section 5's invariants, as 9 to 13.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass

import numpy as np

from ptinto_opt.robot.frames import to_world
from ptinto_opt.robot.geometry import PTINTO, RobotGeometry
from ptinto_opt.robot.trajectory import Trajectory
from ptinto_opt.statics.actuators import actuator_loads
from ptinto_opt.statics.forces import violation
from ptinto_opt.statics.loads import Loads
from ptinto_opt.statics.work import recorded_step_work

FORCE_TOL = 0.5  # [N] equilibrium, friction, f_z >= 0
MOMENT_TOL = 0.5  # [N m] equilibrium
ZERO_TOL = 1e-6  # [N] an unsupported foot's force (the CSV's last decimal)
LOAD_TOL = 0.5  # [N, N m] actuator loads: this or LOAD_REL, whichever is larger
LOAD_REL = 1e-3
WORK_REL = 0.01  # work within 1%
WORK_ABS = 1e-3  # [J] and the summary's rounding


@dataclass(frozen=True)
class Finding:
    """Rows (``mask``, (N,)) breaking one check."""

    mask: np.ndarray
    detail: str
    kind: int = 0


@dataclass(frozen=True)
class StaticsRows:
    """What the checks read: the trajectory with its statics columns, the loads, the local
    centre of mass from the recorded angles (the payload included), the step of the first
    row and the work to match."""

    traj: Trajectory
    loads: Loads
    com: np.ndarray  # (N, 3) [m]
    row0: int = 0
    work_j: float | None = None
    geo: RobotGeometry = PTINTO


Found = Iterator[Finding]


def _equilibrium(s: StaticsRows) -> Found:
    t = s.traj
    f = t.foot_force
    com = to_world(t.body_pos, t.body_rot, s.com)
    force = f.sum(axis=1) - np.array([0.0, 0.0, s.loads.weight])
    moment = np.cross(t.feet_world - com[:, None, :], f).sum(axis=1)
    for kind, (res, tol, unit) in enumerate([(force, FORCE_TOL, "N"),
                                             (moment, MOMENT_TOL, "N m")]):
        err = np.linalg.norm(res, axis=1)
        bad = ~(err <= tol)
        if bad.any():
            k = int(np.argmax(bad))
            what = "force sum" if kind == 0 else "moment about the centre of mass"
            yield Finding(bad, f"{what} off equilibrium by {err[k]:.3f} {unit} at row "
                          f"{k + s.row0}", kind)


def _friction(s: StaticsRows) -> Found:
    t = s.traj
    f, mu = t.foot_force, s.loads.mu
    over = violation(f, mu)
    bad = t.supp & ~(over <= FORCE_TOL)
    if bad.any():
        k, j = (int(v[0]) for v in np.nonzero(bad))
        force = ", ".join(f"{v:.2f}" for v in f[k, j])
        yield Finding(bad.any(axis=1), f"leg {j + 1} force ({force}) N is {over[k, j]:.3f} "
                      f"N outside f_z >= 0 or the friction pyramid (mu = {mu:g}) at row "
                      f"{k + s.row0}")


def _unsupported(s: StaticsRows) -> Found:
    t = s.traj
    bad = ~t.supp & ~(np.abs(t.foot_force) <= ZERO_TOL).all(axis=2)
    if bad.any():
        k, j = (int(v[0]) for v in np.nonzero(bad))
        yield Finding(bad.any(axis=1), f"unsupported leg {j + 1} has a force of "
                      f"{np.linalg.norm(t.foot_force[k, j]):.6f} N at row {k + s.row0}")


def _actuators(s: StaticsRows) -> Found:
    t = s.traj
    want = actuator_loads(t.angles, t.body_rot, t.foot_force, s.loads, s.geo)
    got = (t.a1_torque, t.hip_force, t.knee_force)
    names = ("A1 torque", "hip force", "knee force")
    for kind, (w, g, name) in enumerate(zip(want, got, names, strict=True)):
        err = np.abs(g - w)
        bad = ~(err <= np.maximum(LOAD_TOL, LOAD_REL * np.abs(w)))
        if bad.any():
            k, j = (int(v[0]) for v in np.nonzero(bad))
            unit = "N m" if kind == 0 else "N"
            yield Finding(bad.any(axis=1), f"leg {j + 1} {name} {g[k, j]:.3f} {unit}, "
                          f"{w[k, j]:.3f} {unit} from the recorded angles and forces, at row "
                          f"{k + s.row0}", kind)


def recorded_work(traj: Trajectory, geo: RobotGeometry = PTINTO) -> float:
    """The actuator work [J] of a trajectory's recorded loads and angles."""
    return float(recorded_step_work(traj, geo).sum())


def _work(s: StaticsRows) -> Found:
    if s.work_j is None:
        return
    got = recorded_work(s.traj, s.geo)
    if not abs(got - s.work_j) <= max(WORK_REL * abs(s.work_j), WORK_ABS):
        n = len(s.traj)
        yield Finding(np.arange(n) == n - 1, f"the recorded loads do {got:.3f} J of work, "
                      f"the summary says actuator_work_J = {s.work_j:.3f} J")


@dataclass(frozen=True)
class StaticsCheck:
    text: str
    check: Callable[[StaticsRows], Found]


CHECKS: dict[int, StaticsCheck] = {
    9: StaticsCheck("statics: the feet's forces balance the weight (0.5 N, 0.5 N m)",
                    _equilibrium),
    10: StaticsCheck("statics: f_z >= 0 and the friction pyramid on supported feet (0.5 N)",
                     _friction),
    11: StaticsCheck("statics: no force on unsupported feet", _unsupported),
    12: StaticsCheck("statics: actuator loads from the recorded angles and forces (0.5 N or "
                     "0.1%)", _actuators),
    13: StaticsCheck("statics: actuator work as the summary says (1%)", _work),
}
