"""Dense re-sampling of a solved pace into Step/Deg-resolved rows (a Trajectory).

The paths are the ones the stages declare (:mod:`ptinto_opt.planners.optimiser.sections`): straight
lines for body and feet, linear roll and pitch in the angles section, each cut into the
fewest equal parts within the invariant-6 bounds; angles by the inverse geometry.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ptinto_opt.robot.frames import rot_rpy, rotation_angle, to_local
from ptinto_opt.robot.geometry import DEG_STEP, STEP, angles_from_feet_local
from ptinto_opt.robot.trajectory import Trajectory

SAFETY = 0.98  # fraction of Step / Deg an increment may use


@dataclass(frozen=True)
class Knot:
    """A numeric pose at a section boundary."""

    body: np.ndarray  # (3,) [m]
    roll: float  # [rad]
    pitch: float  # [rad]
    feet: np.ndarray  # (6, 3) world [m]
    yaw: float = 0.0  # [rad], continuous over a run (not wrapped)

    @cached_property
    def rot(self) -> np.ndarray:
        """B = Rz(yaw) Ry(pitch) Rx(roll)."""
        return rot_rpy(self.roll, self.pitch, self.yaw)


@dataclass(frozen=True)
class Segment:
    """The rows of one section before their angles are computed (one inverse-geometry
    pass per pace then serves all its sections)."""

    section: str
    bodies: np.ndarray  # (n, 3) [m]
    rots: np.ndarray  # (n, 3, 3)
    feet: np.ndarray  # (n, 6, 3) world [m]
    supp: np.ndarray  # (n, 6) bool


def pace_rows(pace: int, segments: list[Segment | None]) -> Trajectory:
    """The rows of a pace's sections in order (``None``: a section without motion)."""
    segs = [sg for sg in segments if sg is not None]
    if not segs:
        return _rows(pace, np.zeros(0, dtype=object), np.zeros((0, 3)), np.zeros((0, 3, 3)),
                     np.zeros((0, 6, 3)), np.zeros((0, 6), dtype=bool))
    section = np.repeat(np.array([sg.section for sg in segs], dtype=object),
                        [len(sg.bodies) for sg in segs])
    return _rows(pace, section, *(np.concatenate([getattr(sg, k) for sg in segs])
                                  for k in ("bodies", "rots", "feet", "supp")))


def _rows(pace: int, section: np.ndarray, bodies: np.ndarray, rots: np.ndarray,
          feet: np.ndarray, supp: np.ndarray) -> Trajectory:
    return Trajectory(np.full(len(bodies), pace), section, bodies, rots,
                      angles_from_feet_local(to_local(bodies, rots, feet)), feet, supp)


def linear_segment(section: str, a: Knot, b: Knot, supp: np.ndarray,
                   supp_end: np.ndarray | None = None) -> Segment | None:
    """Rows from ``a`` (excluded) to ``b`` (included) along straight lines, the yaw
    linear from a's to b's (roll and pitch are a's); None when nothing moves."""
    body_move = b.body - a.body
    feet_move = b.feet - a.feet
    # A rotation keeps lengths: without a turn the local feet moves are as long as
    # feet_move - body_move; a turn adds |f| times the turn per row, which invariant 6
    # allows on top of Step.
    move = math.sqrt(max(float(body_move @ body_move),
                         float(((feet_move - body_move) ** 2).sum(axis=1).max())))
    turn = abs(b.yaw - a.yaw)
    if move < 1e-9 and turn < 1e-12:
        return None
    n = max(math.ceil(move / (SAFETY * STEP)), math.ceil(turn * 1.05 / (SAFETY * DEG_STEP)))
    t = np.arange(1, n + 1) / n
    bodies = a.body + t[:, None] * body_move
    feet = a.feet + t[:, None, None] * feet_move
    feet[-1] = b.feet  # exact landing
    s = np.repeat(supp[None], n, axis=0)
    if supp_end is not None:
        s[-1] = supp_end
    if turn == 0.0:
        rots = np.broadcast_to(a.rot, (n, 3, 3))
    else:
        rots = rot_rpy(np.full(n, a.roll), np.full(n, a.pitch), a.yaw + t * (b.yaw - a.yaw))
        rots[-1] = b.rot
    return Segment(section, bodies, rots, feet, s)


def turn_segment(a: Knot, b: Knot) -> Segment | None:
    """Rows of the angles section: roll and pitch linear, body centre and feet fixed;
    None when the body does not turn."""
    theta = float(rotation_angle(a.rot, b.rot))
    span = max(theta, math.hypot(b.roll - a.roll, b.pitch - a.pitch))
    if span < 1e-9:
        return None
    n = math.ceil(span * 1.05 / (SAFETY * DEG_STEP))
    t = np.arange(1, n + 1) / n
    rots = rot_rpy(a.roll + t * (b.roll - a.roll), a.pitch + t * (b.pitch - a.pitch), a.yaw)
    return Segment("angles", np.broadcast_to(a.body, (n, 3)), rots,
                   np.broadcast_to(a.feet, (n, 6, 3)), np.ones((n, 6), dtype=bool))
