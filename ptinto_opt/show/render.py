"""A run as one recorded meshcat scene: terrain, robot, marks and their animation.

Rows are shown as animation keys; a long run is subsampled to at most ``max_frames`` of
them (first and last always), which the viewer interpolates linearly; the supports, the
crosses and the support polygons switch at their exact rows whatever the subsampling.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ptinto_opt.errors import PtintoError
from ptinto_opt.robot.trajectory import STEPS_PER_SECOND, Trajectory
from ptinto_opt.show.marks import (
    add_actuators,
    add_com,
    add_crosses_and_polygons,
    add_forces,
    points,
)
from ptinto_opt.show.record import Animation, recording_visualizer
from ptinto_opt.show.robot import BODY_NODE, RobotScene
from ptinto_opt.show.terrain import add_terrain
from ptinto_opt.terrain.ground import Terrain
from ptinto_opt.viz.animate import frame_rows

MAX_FRAMES = 5000  # default: every row of a 40-pace plan; about 10 MB of page at most
MARGIN = 1.0  # [m] of terrain drawn around everything the robot reaches
FLOOR_TOLERANCE = 0.005  # [m] a supported foot this far off the floor: another terrain


@dataclass(frozen=True)
class Scene:
    """A recorded scene: meshcat's commands (msgpack bytes, in order), the animation they
    end with, the shown rows, and what the page's controls need."""

    commands: list[bytes]
    animation: Animation
    rows: np.ndarray
    sections: list[tuple[int, int, str]]  # (first row, pace, section) of each run
    n_rows: int
    body_node: str
    fps: float
    forces: bool


def check_on_terrain(traj: Trajectory, terrain: Terrain, source: str) -> None:
    """A trajectory whose supported feet are not on ``terrain``'s floor was planned on
    another terrain: refused with the first such row."""
    floor = terrain.floor(traj.feet_world)
    off = traj.supp & (np.abs(traj.feet_world[..., 2] - floor) > FLOOR_TOLERANCE)
    if np.any(off):
        r, j = np.argwhere(off)[0]
        raise PtintoError(
            f"{source}: row {r}: supported foot {j + 1} is at z = "
            f"{traj.feet_world[r, j, 2]:.3f} m, but the floor of terrain {terrain.name!r} "
            f"there is at {floor[r, j]:.3f} m: was the run planned on another terrain?")


def section_runs(traj: Trajectory) -> list[tuple[int, int, str]]:
    """(first row, pace, section) of every run of rows with the same pace and section."""
    key = list(zip(traj.pace.tolist(), traj.section.tolist(), strict=True))
    return [(r, int(p), str(s)) for r, (p, s) in enumerate(key) if r == 0 or key[r - 1] != (p, s)]


def build_scene(traj: Trajectory, terrain: Terrain, forces: np.ndarray | None = None,
                max_frames: int = MAX_FRAMES, loads=None) -> Scene:
    """Record ``traj`` on ``terrain`` (``forces``: (N, 6, 3) foot forces [N], or None)."""
    if len(traj) == 0:
        raise PtintoError("the trajectory has no rows to show")
    rows = frame_rows(len(traj), None, max_frames)
    vis, recorder = recording_visualizer()
    vis["/Grid"].set_property("visible", False)  # the floor and blocks are drawn instead
    robot = RobotScene(vis)
    robot.viz.setBackgroundColor("gray")
    pts = points(traj, rows, loads)  # the CoM with the run's payload
    reach = np.concatenate([p.reshape(-1, 3) for p in pts.legs.values()])
    add_terrain(vis, terrain, reach.min(axis=0)[:2] - MARGIN, reach.max(axis=0)[:2] + MARGIN)
    anim = Animation(vis, STEPS_PER_SECOND)
    robot.animate(anim, traj, rows)
    add_actuators(vis, anim, pts)
    add_crosses_and_polygons(vis, anim, traj)
    add_com(vis, anim, traj, pts)
    if forces is not None:
        add_forces(vis, anim, pts, forces)
    recorder.send(anim.command(int(rows[-1])))
    return Scene(recorder.commands, anim, rows, section_runs(traj), len(traj),
                 f"/meshcat/{BODY_NODE}", STEPS_PER_SECOND, forces is not None)

