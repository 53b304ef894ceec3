"""The start pose (PTINTO.md sections 3 and 9).

On a block grid the robot starts in the rest pose: the six rest footprints must stand on
one height (section 3, :func:`~ptinto_opt.terrain.ground.check_start`). On a survey
(``Terrain.outside_is_ground`` False) the robot starts on uneven ground: each foot of the
rest pose's plan-view layout stands on its Floor, the body is level at the heading given,
its height the rest height above the feet's mean height, and the angles come from the
inverse geometry; a posture outside Table I, or with a stability margin below 5 cm, is a
StartError naming the heights under the six feet. Where the six Floors are equal, that
posture is the rest pose.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ptinto_opt.errors import StartError
from ptinto_opt.robot.frames import heading as heading_of
from ptinto_opt.robot.frames import rot_z, to_local, to_world
from ptinto_opt.robot.geometry import (
    PTINTO,
    RobotGeometry,
    admissible,
    angles_from_feet_local,
    feet_local,
    rest_angles,
)
from ptinto_opt.terrain.ground import (
    Terrain,
    check_coordinates,
    check_footholds,
    check_start,
    rest_feet_world,
)

START_MARGIN = 0.05  # [m] the least stability margin of a start on uneven ground
LAYOUT_TOL = 1e-6  # [m] a first row's feet against the rest layout, its body height


@dataclass(frozen=True)
class StartPose:
    """Where a run starts.

    Attributes:
        body_pos: the body centre Ol [m], (3,).
        body_rot: B = Rz(heading), (3, 3).
        angles: the 18 angles [rad], (6, 3).
        feet: the world feet [m], (6, 3), each on its Floor.
        floor_z: the feet's mean height [m] (on a block grid, their one height).
    """

    body_pos: np.ndarray
    body_rot: np.ndarray
    angles: np.ndarray
    feet: np.ndarray
    floor_z: float


def _rest(start_xy: tuple[float, float], floor_z: float, geo: RobotGeometry,
          heading: float) -> StartPose:
    body = np.array([start_xy[0], start_xy[1], floor_z + geo.body_height])
    return StartPose(body, rot_z(heading), rest_angles(geo),
                     rest_feet_world(start_xy, floor_z, geo, heading), floor_z)


def start_pose(terrain: Terrain, start_xy: tuple[float, float],
               geo: RobotGeometry = PTINTO, heading: float = 0.0) -> StartPose:
    """The start pose of a run from ``start_xy`` [m] at ``heading`` [rad].

    Args:
        terrain: a block grid (section 3's rule) or a survey (section 9's).
        start_xy: the body centre's plan-view position [m].
        geo: the robot.
        heading: the start heading [rad] (B = Rz(heading)).

    Returns:
        The pose: on a block grid, or on a survey where the six Floors are equal, the rest
        pose on them; else section 9's posture on uneven ground.

    Raises:
        StartError: the start is beyond the coordinate limit, a footprint falls off the
            footholds, or (block grid) the Floors differ, or (survey) the posture is
            outside Table I or its stability margin is below 5 cm.
    """
    if terrain.outside_is_ground:
        return _rest(start_xy, check_start(terrain, start_xy, geo, heading), geo, heading)
    x, y = check_coordinates(start_xy, "start", StartError)
    where = f"start ({x:g} m, {y:g} m)"
    layout = rest_feet_world((x, y), 0.0, geo, heading)
    check_footholds(terrain, layout, where, StartError)
    floors = terrain.floor(layout)
    if np.ptp(floors) <= 1e-12:
        pose = _rest((x, y), float(floors[0]), geo, heading)
    else:
        feet = layout.copy()
        feet[:, 2] = floors
        body = np.array([x, y, float(floors.mean()) + geo.body_height])
        rot = rot_z(heading)
        pose = StartPose(body, rot, angles_from_feet_local(to_local(body, rot, feet), geo),
                         feet, float(floors.mean()))
    _check_posture(pose, floors, f"{terrain.name}: {where}", geo)
    return pose


def _check_posture(pose: StartPose, floors: np.ndarray, where: str,
                   geo: RobotGeometry) -> None:
    """Refuse a survey start posture outside Table I or with too small a margin.

    Args:
        pose: the posture on the six Floors.
        floors: the Floor heights under legs 1-6 [m], (6,).
        where: the terrain and start the message names.
        geo: the robot.

    Raises:
        StartError: a leg outside Table I, or a stability margin below 5 cm; one line
            naming ``where`` and the six heights [cm].
    """
    body, rot, angles, feet = pose.body_pos, pose.body_rot, pose.angles, pose.feet
    ok = admissible(angles, geo)
    from ptinto_opt.robot.model import com_local  # deferred: pinocchio
    from ptinto_opt.statics.margins import support_margin

    margin = (support_margin(to_world(body, rot, com_local(angles, geo))[:2], feet[:, :2])
              if ok.all() else -np.inf)
    if not ok.all() or not margin >= START_MARGIN:
        heights = ", ".join(f"{100 * z:g}" for z in floors)
        out = [str(j + 1) for j in np.flatnonzero(~ok)]
        why = ((f"leg {out[0]} leaves" if len(out) == 1 else f"legs {', '.join(out)} leave")
               + " Table I" if not ok.all() else
               f"its stability margin {100 * margin:.1f} cm is below {100 * START_MARGIN:g} cm")
        raise StartError(f"{where}: the feet of legs 1-6 stand on heights {heights} cm; "
                         f"the start posture on them is not admissible: {why}")


def start_fault(body_pos: np.ndarray, body_rot: np.ndarray, angles: np.ndarray,
                feet: np.ndarray, supp: np.ndarray, terrain: Terrain,
                geo: RobotGeometry = PTINTO) -> str | None:
    """What keeps a first row from being a start pose (invariant 0), or None.

    On a block grid the row must be the rest pose (angles 0/75/75 deg, B = Rz(its
    heading), all six feet supported); on a survey, section 9's start: B = Rz(its heading),
    all six supported, the feet's plan view the rest layout about the body, the body the
    rest height above their mean height, its stability margin at least 5 cm (the angles,
    and the feet on their Floors, are invariants 1, 2 and 4).

    Args:
        body_pos, body_rot, angles, feet, supp: the row's body centre [m] (3,), B (3, 3),
            angles [rad] (6, 3), world feet [m] (6, 3) and supports (6,).
        terrain: the run's terrain.
        geo: the robot.
    """
    psi = heading_of(body_rot)
    level = np.abs(body_rot - rot_z(psi)).max() < 1e-6 and bool(np.all(supp))
    if terrain.outside_is_ground:
        rest = np.abs(angles - np.asarray(geo.rest_angles)).max() < 1e-6
        return None if (rest and level) else "the first row is not the rest pose"
    layout = to_world(body_pos, rot_z(psi), feet_local(rest_angles(geo), geo))
    off = np.abs(feet[:, :2] - layout[:, :2]).max()
    high = abs(body_pos[2] - feet[:, 2].mean() - geo.body_height)
    if not (level and off < LAYOUT_TOL and high < LAYOUT_TOL):
        return ("the first row is not the start pose on a survey (B = Rz(heading), all "
                "feet supported, the rest layout in plan view, the body the rest height "
                f"above the feet's mean height): feet {100 * off:.4f} cm off the layout, "
                f"body {100 * high:.4f} cm off its height")
    from ptinto_opt.robot.model import com_local  # deferred: pinocchio
    from ptinto_opt.statics.margins import support_margin

    margin = support_margin(to_world(body_pos, body_rot, com_local(angles, geo))[:2],
                            feet[:, :2])
    if not margin >= START_MARGIN - 1e-9:
        return (f"the first row's stability margin {100 * margin:.2f} cm is below the "
                f"start's {100 * START_MARGIN:g} cm")
    return None
