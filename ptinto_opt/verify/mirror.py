"""The time-reversal mirror: a trajectory run backwards and mirrored front to back.

PTinto is symmetric front to back (legs 1 <-> 3 and 4 <-> 6 swap, 2 and 5 stay, A1 changes
sign), and every invariant of PTINTO.md section 5 holds backwards in time as well, so the
image of a valid walk is a valid walk on the mirrored ground: a step climbed proves that
the same step can be descended.
"""

from __future__ import annotations

import numpy as np

from ptinto_opt.robot.frames import mirror_rot_x, mirror_x
from ptinto_opt.robot.trajectory import Trajectory
from ptinto_opt.terrain.ground import BLOCK, Terrain

LEG_MIRROR = np.array([2, 1, 0, 5, 4, 3])  # 0-based: leg k of the image is leg LEG_MIRROR[k]


def mirror_terrain(terrain: Terrain, start_xy: tuple[float, float], goal_x: float) -> Terrain:
    """The grid reversed along x (row i -> rows - 1 - i), about x = L / 2, L = rows * 0.5 m.

    Outside the grid the floor is Z = 0 on both sides, so the mirror is exact there too.
    For ``step-up:H`` (20 rows) this puts the edge between rows 13 and 14: rows 0-13 at H,
    not ``step-down:H``'s rows 0-5 (the same step 4 m further on)."""
    return Terrain(terrain.heights_cm[::-1].copy(), f"{terrain.name} mirrored",
                   (float(start_xy[0]), float(start_xy[1])), float(goal_x))


def reverse_and_mirror(traj: Trajectory, terrain: Terrain) -> tuple[Trajectory, Terrain]:
    """``traj`` reversed in time and mirrored front to back, and the mirrored terrain.

    Positions map x -> L - x (L the terrain's length along x), B -> M B M with
    M = diag(-1, 1, 1), legs and supports are permuted by :data:`LEG_MIRROR` and A1 changes
    sign (A2, A3 and the actuator lengths are kept). Pace p of P becomes P + 1 - p. The
    sections are the rows' recorded (forward) names: a reversed raise is really a lower.
    The image does not start in the rest pose: check it with ``check_start=False``.
    The mirrored terrain starts where the image starts and has its end as the goal.
    Applied twice (to the image and its terrain) it gives back ``traj`` and the grid.
    """
    length = terrain.heights_cm.shape[0] * BLOCK
    back = slice(None, None, -1)

    def legs(a: np.ndarray | None) -> np.ndarray | None:
        return None if a is None else a[back][:, LEG_MIRROR].copy()

    angles = legs(traj.angles)
    angles[..., 0] = -angles[..., 0]
    body = mirror_x(traj.body_pos[back], length)
    image = Trajectory(
        pace=int(traj.pace.max()) + 1 - traj.pace[back],
        section=traj.section[back].copy(),
        body_pos=body,
        body_rot=mirror_rot_x(traj.body_rot[back]),
        angles=angles,
        feet_world=mirror_x(legs(traj.feet_world), length),
        supp=legs(traj.supp),
        hip_act=legs(traj.hip_act),
        knee_act=legs(traj.knee_act),
        quat_norm=None if traj.quat_norm is None else traj.quat_norm[back].copy(),
    )
    return image, mirror_terrain(terrain, (body[0, 0], body[0, 1]), body[-1, 0])
