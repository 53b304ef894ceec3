"""Actuator work and cost of transport (PTINTO.md section 8).

Between consecutive states each linear actuator does |F_mean dl| and each A1 motor
|tau_mean dA1| (the means of the two states' loads; dA1 in rad); the run's work W sums
them over all steps, six legs and three actuators each. Cost of transport =
W / (m_total g path length), undefined (None) below 1 cm of path.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ptinto_opt.robot.geometry import PTINTO, RobotGeometry

if TYPE_CHECKING:
    from ptinto_opt.robot.trajectory import Trajectory

MIN_PATH_M = 0.01  # [m] below this a cost of transport is undefined


def step_work(a1: np.ndarray, hip_len: np.ndarray, knee_len: np.ndarray, tau: np.ndarray,
              hip: np.ndarray, knee: np.ndarray) -> np.ndarray:
    """The work of every step between consecutive states, (n - 1,) [J], from the states'
    A1 [rad], actuator lengths [m] and loads [N m, N], each (n, 6)."""

    def part(load: np.ndarray, travel: np.ndarray) -> np.ndarray:
        return np.abs(0.5 * (load[1:] + load[:-1]) * np.diff(travel, axis=0)).sum(axis=1)

    return part(tau, a1) + part(hip, hip_len) + part(knee, knee_len)


def recorded_step_work(traj: Trajectory, geo: RobotGeometry = PTINTO) -> np.ndarray:
    """:func:`step_work` of a trajectory's recorded loads and its angles, (n - 1,) [J]."""
    hip_len, knee_len = traj.actuators(geo)
    return step_work(traj.angles[..., 0], hip_len, knee_len, traj.a1_torque,
                     traj.hip_force, traj.knee_force)


def path_steps(body_pos: np.ndarray) -> np.ndarray:
    """Horizontal length of each step of the body centre's path, (n - 1,) [m]."""
    d = np.diff(body_pos[:, :2], axis=0)
    return np.hypot(d[:, 0], d[:, 1])


def cost_of_transport(work_j: float, total_mass: float, g: float, path_m: float
                      ) -> float | None:
    """W / (m_total g path), or None below :data:`MIN_PATH_M` of path."""
    if not path_m >= MIN_PATH_M:
        return None
    return work_j / (total_mass * g * path_m)
