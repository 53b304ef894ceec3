"""The robot's world points at chosen rows of a trajectory, ready to draw.

Points come from the recorded angles by direct geometry (:func:`leg_points_local`) and the
recorded body pose (:func:`ptinto_opt.robot.frames.to_world`, PTINTO.md section 2).
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from ptinto_opt.robot.frames import heading, to_world
from ptinto_opt.robot.geometry import PTINTO, LegPoints, RobotGeometry, leg_points_local
from ptinto_opt.robot.trajectory import STEPS_PER_SECOND, Trajectory
from ptinto_opt.statics.loads import Loads


@dataclass(frozen=True)
class RobotFrame:
    """World points of the robot in one recorded state [m].

    Attributes:
        row: row index in the trajectory (the ``step`` column).
        pace, section: as recorded.
        body_pos: body centre (3,).
        body_top, body_bottom: the body prism's hexagon vertices at z = +-half height on the
            six leg edges, legs 1..6 in order (counter-clockwise), (6, 3).
        legs: the leg points V1, V2, knee, S, T and foot, in the world, each (6, 3).
        supp: supported feet, (6,) bool.
        com: centre of mass (3,).
        heading: the body's heading [rad] (PTINTO.md section 7).
    """

    row: int
    pace: int
    section: str
    body_pos: np.ndarray
    body_top: np.ndarray
    body_bottom: np.ndarray
    legs: LegPoints
    supp: np.ndarray
    com: np.ndarray
    heading: float = 0.0

    @property
    def t_s(self) -> float:
        return self.row / STEPS_PER_SECOND

    @property
    def supported_feet(self) -> np.ndarray:
        """World centres of the supported feet, (k, 3)."""
        return self.legs.foot[self.supp]

    def all_points(self) -> np.ndarray:
        """Every drawn point, (48, 3)."""
        return np.concatenate([self.body_top, self.body_bottom]
                              + [getattr(self.legs, f.name) for f in fields(LegPoints)])


def robot_frames(traj: Trajectory, rows: np.ndarray | list[int],
                 geo: RobotGeometry = PTINTO, loads=None) -> list[RobotFrame]:
    """The robot's world points at the given rows (vectorised over rows); the centre of
    mass with ``loads``' payload (a :class:`~ptinto_opt.statics.loads.Loads`) where given."""
    rows = np.asarray(rows, dtype=int)
    pos, rot, ang = traj.body_pos[rows], traj.body_rot[rows], traj.angles[rows]
    pts = leg_points_local(ang, geo)
    n = len(rows)
    top = np.broadcast_to(geo.v1_local * [1.0, 1.0, 0.0] + [0.0, 0.0, geo.body_half_height],
                          (n, 6, 3))
    bottom = top * [1.0, 1.0, -1.0]
    body_top, body_bottom = (to_world(pos, rot, arr) for arr in (top, bottom))
    legs = {f.name: to_world(pos, rot, getattr(pts, f.name)) for f in fields(LegPoints)}
    com = to_world(pos, rot, (Loads.of(geo) if loads is None else loads).com_local(pts))
    psi = heading(rot)
    return [RobotFrame(row=int(r), pace=int(traj.pace[r]), section=str(traj.section[r]),
                       body_pos=pos[k], body_top=body_top[k], body_bottom=body_bottom[k],
                       legs=LegPoints(**{name: arr[k] for name, arr in legs.items()}),
                       supp=np.asarray(traj.supp[r], dtype=bool), com=com[k],
                       heading=float(psi[k]))
            for k, r in enumerate(rows)]
