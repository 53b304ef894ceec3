"""Dense re-sampling of a solved pace into Step/Deg-resolved rows (a Trajectory).

The paths are the ones the stages declare (:mod:`ptinto_opt.optimiser.sections`):
straight lines for body and feet, linear roll and pitch in the angles section. Each
segment is cut into the fewest equal parts that keep every increment within the
invariant-6 bounds (body <= Step, turn <= Deg, feet <= Step in the local frame), with a
small safety factor; the angles come from the closed-form inverse geometry.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..geometry import DEG_STEP, STEP, angles_from_feet_local
from ..trajectory import Trajectory, rotation_angle

SAFETY = 0.98  # fraction of Step / Deg an increment may use


def rot_rp(roll: float, pitch: float) -> np.ndarray:
    """B = Ry(pitch) Rx(roll), as :func:`ptinto_opt.optimiser.symbolic.rot_rpy` with yaw 0."""
    return np.array(pin.rpy.rpyToMatrix(float(roll), float(pitch), 0.0))


@dataclass(frozen=True)
class Knot:
    """A numeric pose at a section boundary."""

    body: np.ndarray  # (3,) [m]
    roll: float  # [rad]
    pitch: float  # [rad]
    feet: np.ndarray  # (6, 3) world [m]

    @property
    def rot(self) -> np.ndarray:
        return rot_rp(self.roll, self.pitch)


def _rows(pace: int, section: str, bodies: np.ndarray, rots: np.ndarray,
          feet: np.ndarray, supp: np.ndarray) -> Trajectory:
    local = np.einsum("nji,nkj->nki", rots, feet - bodies[:, None, :])
    n = len(bodies)
    return Trajectory(np.full(n, pace), np.full(n, section, dtype=object), bodies, rots,
                      angles_from_feet_local(local), feet, supp)


def _no_rows() -> Trajectory:
    return _rows(0, "", np.zeros((0, 3)), np.zeros((0, 3, 3)), np.zeros((0, 6, 3)),
                 np.zeros((0, 6), dtype=bool))


def linear_segment(pace: int, section: str, a: Knot, b: Knot, supp: np.ndarray,
                   supp_end: np.ndarray | None = None) -> Trajectory:
    """Rows from ``a`` (excluded) to ``b`` (included) along straight lines."""
    rot = a.rot
    fa = (a.feet - a.body) @ rot
    fb = (b.feet - b.body) @ rot
    move = max(np.linalg.norm(b.body - a.body), np.linalg.norm(fb - fa, axis=1).max())
    if move < 1e-9:
        return _no_rows()
    n = math.ceil(move / (SAFETY * STEP))
    t = np.arange(1, n + 1) / n
    bodies = a.body + t[:, None] * (b.body - a.body)
    feet = a.feet + t[:, None, None] * (b.feet - a.feet)
    feet[-1] = b.feet  # exact landing
    s = np.tile(supp, (n, 1))
    if supp_end is not None:
        s[-1] = supp_end
    return _rows(pace, section, bodies, np.tile(rot, (n, 1, 1)), feet, s)


def turn_segment(pace: int, a: Knot, b: Knot) -> Trajectory:
    """Rows of the angles section: roll and pitch linear, body centre and feet fixed."""
    theta = float(rotation_angle(a.rot.T @ b.rot))
    span = max(theta, math.hypot(b.roll - a.roll, b.pitch - a.pitch))
    if span < 1e-9:
        return _no_rows()
    n = math.ceil(span * 1.05 / (SAFETY * DEG_STEP))
    t = np.arange(1, n + 1) / n
    rots = np.array([rot_rp(a.roll + s * (b.roll - a.roll), a.pitch + s * (b.pitch - a.pitch))
                     for s in t])
    bodies = np.tile(a.body, (n, 1))
    feet = np.tile(a.feet, (n, 1, 1))
    return _rows(pace, "angles", bodies, rots, feet, np.ones((n, 6), dtype=bool))
