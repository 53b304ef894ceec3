"""The statics of a trajectory (PTINTO.md section 8), all at once or part by part.

:class:`StaticsStream` takes the states in consecutive parts (a streamed export), carrying
the last state of each part into the next for the work; :func:`compute_statics` is the
whole trajectory in one part, as a :class:`Statics` record.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ptinto_opt.errors import StaticsError
from ptinto_opt.robot.frames import to_world
from ptinto_opt.robot.geometry import PTINTO, RobotGeometry, leg_points_local
from ptinto_opt.robot.trajectory import Trajectory
from ptinto_opt.statics.actuators import actuator_loads
from ptinto_opt.statics.forces import ForceSolver
from ptinto_opt.statics.loads import Loads
from ptinto_opt.statics.work import cost_of_transport, path_steps, step_work


@dataclass(frozen=True)
class Statics:
    """Section 8's loads of one trajectory.

    Attributes:
        foot_force: ground force on each foot, world frame, (n, 6, 3) [N].
        a1_torque, hip_force, knee_force: (n, 6) [N m, N, N] (forces positive pushing
            the actuator's ends apart, torques towards +A1).
        work_j: actuator work W over the run [J].
        path_length_m: horizontal length of the body centre's path [m].
        cost_of_transport: W / (m_total g path), None below 1 cm of path.
        peak_hip_force_n, peak_knee_force_n, peak_a1_torque_nm: largest absolute values.
        time_s: compute time of the statics [s].
        qp_states: states whose forces needed the QP solver (an active inequality).
        loads: the masses, payload and mu used.
    """

    foot_force: np.ndarray
    a1_torque: np.ndarray
    hip_force: np.ndarray
    knee_force: np.ndarray
    work_j: float
    path_length_m: float
    cost_of_transport: float | None
    peak_hip_force_n: float
    peak_knee_force_n: float
    peak_a1_torque_nm: float
    time_s: float
    qp_states: int
    loads: Loads


def state_loads(traj: Trajectory, solver: ForceSolver, geo: RobotGeometry = PTINTO,
                first_row: int = 0) -> tuple[np.ndarray, ...]:
    """(foot forces (n, 6, 3), tau_a1, F_hip, F_knee (n, 6) each) of every state, and the
    hip and knee actuator lengths (n, 6) [m]; rows are named from ``first_row`` on where
    one has no equilibrium (``solver.failure``)."""
    pts = leg_points_local(traj.angles, geo)
    com = to_world(traj.body_pos, traj.body_rot, solver.loads.com_local(pts))

    def where(i: int) -> str:
        return (f"row {first_row + i} (pace {int(traj.pace[i])}, section "
                f"{traj.section[i]})")

    forces = solver.solve(traj.feet_world, traj.supp, com, where)
    tau, hip, knee = actuator_loads(traj.angles, traj.body_rot, forces, solver.loads, geo)
    return forces, tau, hip, knee, pts.hip_actuator, pts.knee_actuator


class StaticsStream:
    """Statics of a trajectory handed over in consecutive parts (:meth:`add`)."""

    def __init__(self, loads: Loads | None = None, geo: RobotGeometry = PTINTO):
        self.loads = Loads.of(geo) if loads is None else loads
        self.geo = geo
        self.solver = ForceSolver(self.loads)
        self.rows = 0
        self.work_j = self.path_length_m = self.time_s = 0.0
        self.peaks = np.zeros(3)  # |hip|, |knee|, |tau| [N, N, N m]
        self._last: tuple[np.ndarray, ...] | None = None  # a1, lengths, loads, body

    def add(self, part: Trajectory, strict: bool = True) -> Trajectory:
        """``part`` (the states after those added so far) carrying its statics. A state
        without static equilibrium raises :class:`StaticsError` when ``strict``;
        otherwise it carries the least-squares forces (which the checker refuses) and
        :attr:`failure` names the first such state."""
        t0 = time.perf_counter()
        before = self.solver.failures
        forces, tau, hip, knee, hip_len, knee_len = state_loads(part, self.solver,
                                                                self.geo, self.rows)
        now = (part.angles[..., 0], hip_len, knee_len, tau, hip, knee, part.body_pos)
        series = now if self._last is None else tuple(
            np.concatenate([a, b]) for a, b in zip(self._last, now, strict=True))
        self.work_j += float(step_work(*series[:6]).sum())
        self.path_length_m += float(path_steps(series[6]).sum())
        if len(part):
            self.peaks = np.maximum(self.peaks, [np.abs(hip).max(), np.abs(knee).max(),
                                                 np.abs(tau).max()])
            self._last = tuple(x[-1:] for x in now)
        self.rows += len(part)
        self.time_s += time.perf_counter() - t0
        if strict and self.solver.failures > before:
            raise StaticsError(self.solver.failure)
        return part.with_statics(forces, tau, hip, knee)

    @property
    def failure(self) -> str | None:
        """The first state without static equilibrium, and why (None: there is none)."""
        return self.solver.failure

    @property
    def cost_of_transport(self) -> float | None:
        return cost_of_transport(self.work_j, self.loads.total_mass, self.loads.g,
                                 self.path_length_m)

    def summary(self) -> dict:
        """Section 8's summary.json fields, and the statics' own time and QP count."""
        cot = self.cost_of_transport
        return {
            **self.loads.summary(),
            "actuator_work_J": round(self.work_j, 3),
            "cost_of_transport": None if cot is None else round(cot, 6),
            "peak_hip_force_N": round(float(self.peaks[0]), 3),
            "peak_knee_force_N": round(float(self.peaks[1]), 3),
            "peak_a1_torque_Nm": round(float(self.peaks[2]), 3),
            "statics_time_s": round(self.time_s, 4),
            "statics_qp_states": self.solver.qp_states,
            **({} if self.failure is None else {
                "statics_error": self.failure,
                "statics_infeasible_states": self.solver.failures}),
        }


def compute_statics(traj: Trajectory, loads: Loads | None = None,
                    geo: RobotGeometry = PTINTO) -> Statics:
    """The statics of every state of ``traj``, and its work, peaks and cost of transport."""
    stream = StaticsStream(loads, geo)
    done = stream.add(traj)
    return Statics(done.foot_force, done.a1_torque, done.hip_force, done.knee_force,
                   stream.work_j, stream.path_length_m, stream.cost_of_transport,
                   *(float(p) for p in stream.peaks), stream.time_s,
                   stream.solver.qp_states, stream.loads)


def force_bound_breach(rows: Trajectory, loads: Loads | None, bound: float | None
                       ) -> str | None:
    """Why ``rows`` break the actuator force ``bound`` by section 8's statics (the QP's
    forces, as the export computes them), or None.

    Args:
        rows: the states.
        loads: payload and friction (None: none and the default).
        bound: the largest hip or knee actuator force allowed [N] (None: no bound).

    Returns:
        The reason, naming the peak force [N], or None within the bound or without one.
    """
    if bound is None or len(rows) == 0:
        return None
    st = compute_statics(rows, loads)
    peak = max(st.peak_hip_force_n, st.peak_knee_force_n)
    if peak <= bound:
        return None
    return f"an actuator force of {peak:.1f} N beyond the bound {bound:g} N"
