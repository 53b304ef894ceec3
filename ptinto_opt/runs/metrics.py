"""Numbers that compare runs: strides, posture, motor travel, planning cost."""

from __future__ import annotations

import numpy as np

from ptinto_opt.robot.frames import heading
from ptinto_opt.robot.geometry import PTINTO, RobotGeometry
from ptinto_opt.robot.trajectory import Trajectory
from ptinto_opt.statics.work import MIN_PATH_M, path_steps


def pace_advances(traj: Trajectory) -> np.ndarray:
    """Body x advance of each pace p = 1..max [m]: x at the last row of pace p minus x at the
    last row of pace p - 1 (the first row for p = 1); 0 for a pace without rows."""
    x = traj.body_pos[:, 0]
    prev = x[0]
    out = []
    for p in range(1, int(np.max(traj.pace)) + 1):
        idx = np.nonzero(traj.pace == p)[0]
        if len(idx) == 0:
            out.append(0.0)
            continue
        out.append(float(x[idx[-1]] - prev))
        prev = x[idx[-1]]
    return np.array(out)


def swing_legs(traj: Trajectory) -> dict[int, np.ndarray]:
    """The legs each pace swings: those unsupported at some row of the pace.

    Args:
        traj: the trajectory (its ``pace`` and ``supp`` columns).

    Returns:
        {pace: (6,) bool}, for each pace with rows.
    """
    return {int(p): ~traj.supp[traj.pace == p].all(axis=0) for p in np.unique(traj.pace)}


def gait_paces(swings) -> dict[str, int]:
    """The count of paces by the size of their swing set (PTINTO.md section 10).

    Args:
        swings: each pace's swing legs, (6,) bool (as :func:`swing_legs` gives them).

    Returns:
        {"1": paces swinging one leg, "2": two, "3": a tripod}; a pace that swings no
        leg is in none.
    """
    out = {"1": 0, "2": 0, "3": 0}
    for legs in swings:
        n = str(int(np.count_nonzero(legs)))
        if n in out:
            out[n] += 1
    return out


def path_length_m(traj: Trajectory) -> float:
    """Horizontal length of the body centre's path [m] (PTINTO.md section 7)."""
    return float(path_steps(traj.body_pos).sum())


def heading_deg(traj: Trajectory) -> float:
    """The heading of the last state [deg], in (-180, 180] (PTINTO.md section 7)."""
    return float(np.degrees(heading(traj.body_rot[-1])))


def rounded_heading(deg: float, digits: int) -> float:
    """A heading [deg] rounded, still in (-180, 180] (-180 reads as 180, -0 as 0)."""
    out = round(deg, digits) + 0.0  # + 0.0: -0.0 becomes 0.0
    return 180.0 if out <= -180.0 else out


def per_metre(value: float, path_m: float) -> float | None:
    """``value`` per metre of path, None below 1 cm of path (PTINTO.md section 7)."""
    return value / path_m if path_m >= MIN_PATH_M else None


def mean_angle_offset_deg(traj: Trajectory, geo: RobotGeometry = PTINTO) -> float:
    """Mean |angle - mid-range| over every row and all 18 angles [deg]."""
    return float(np.degrees(np.abs(traj.angles - geo.mid_angles).mean()))


def motor_travel(traj: Trajectory, geo: RobotGeometry = PTINTO) -> tuple[float, float]:
    """Total travel of the 12 linear actuators [m] and of the 6 A1 motors [deg]."""
    hip, knee = traj.actuators(geo)
    linear = float(np.abs(np.diff(hip, axis=0)).sum() + np.abs(np.diff(knee, axis=0)).sum())
    rotary = float(np.degrees(np.abs(np.diff(traj.angles[:, :, 0], axis=0)).sum()))
    return linear, rotary


def run_metrics(result, margins_min_m: float) -> dict:
    """The comparison record of a :class:`~ptinto_opt.runs.result.RunResult`."""
    adv = pace_advances(result.trajectory)
    linear, rotary = motor_travel(result.trajectory)
    dist = result.distance_m
    path = path_length_m(result.trajectory)
    times = np.asarray(result.pace_times_s) if result.pace_times_s else np.zeros(0)
    return {
        "method": result.method,
        "status": result.status,
        "paces": result.paces,
        "distance_m": round(dist, 4),
        "mean_stride_m": round(float(adv.mean()), 4) if len(adv) else 0.0,
        "best_stride_m": round(float(adv.max()), 4) if len(adv) else 0.0,
        "min_margin_m": round(margins_min_m, 4),
        "mean_angle_offset_deg": round(mean_angle_offset_deg(result.trajectory), 3),
        "actuator_travel_m": round(linear, 3),
        "a1_travel_deg": round(rotary, 1),
        "wall_time_s": round(result.wall_time_s, 3),
        "median_pace_time_s": round(float(np.median(times)), 4) if len(times) else 0.0,
        "path_length_m": round(path, 4),
        "heading_deg": rounded_heading(heading_deg(result.trajectory), 4),
        "time_per_m_s": (None if (per_m := per_metre(result.wall_time_s, path)) is None
                         else round(per_m, 4)),
    }
