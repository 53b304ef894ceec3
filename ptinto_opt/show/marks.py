"""What the viewer draws besides the URDF's links, as recorded meshcat objects and animation
tracks: the two actuators of each leg (their length changes, so each is a unit rod moved,
turned and stretched between its end points every shown row), the supported-foot crosses,
the support polygons, the centre of mass, and the foot forces as arrows.

Positions, supports and the centre of mass are those of the 2-D views
(:func:`ptinto_opt.viz.scene.robot_frames`, :func:`ptinto_opt.viz.stability.support_hull`).
"""

from __future__ import annotations

from dataclasses import dataclass

import meshcat
import meshcat.geometry as mg
import meshcat.transformations as tf
import numpy as np

from ptinto_opt.robot.geometry import LEG_NAMES
from ptinto_opt.robot.trajectory import Trajectory
from ptinto_opt.show.record import ROOT, Animation
from ptinto_opt.show.terrain import colour
from ptinto_opt.viz.draw import COLORS
from ptinto_opt.viz.scene import robot_frames
from ptinto_opt.viz.stability import support_hull

FORCE_SCALE = 1e-3  # [m/N] arrow length per newton: 1 m per kN
MIN_FORCE = 1.0  # [N] smaller forces draw no arrow
ACTUATORS = (("hip", "v2", "knee", 0.016), ("knee", "s", "t", 0.013))  # name, ends, radius
LIFT = 0.004  # [m] marks on the ground are drawn this far above it
FORCE_COLOUR = "#c00000"


@dataclass(frozen=True)
class Points:
    """World points at the shown ``rows`` (n,) [m]: each leg point (n, 6, 3) by name, the
    centre of mass (n, 3)."""

    rows: np.ndarray
    legs: dict[str, np.ndarray]
    com: np.ndarray


def points(traj: Trajectory, rows: np.ndarray, loads=None) -> Points:
    frames = robot_frames(traj, rows, loads=loads)
    legs = {k: np.array([getattr(f.legs, k) for f in frames])
            for k in ("v1", "v2", "knee", "s", "t", "foot")}
    return Points(rows, legs, np.array([f.com for f in frames]))


def y_to(d: np.ndarray) -> np.ndarray:
    """Quaternions [x, y, z, w] turning +y onto the unit vectors ``d`` (n, 3), the shortest
    way (a half turn about x for -y)."""
    q = np.stack([d[:, 2], np.zeros(len(d)), -d[:, 0], 1.0 + d[:, 1]], axis=1)
    q[q[:, 3] < 1e-9] = (1.0, 0.0, 0.0, 0.0)
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def _along(anim: Animation, node: str, rows, a: np.ndarray, b: np.ndarray, mid: bool) -> np.ndarray:
    """Key ``node`` (a unit-long object along +y) from a to b at each row; the lengths."""
    v = b - a
    length = np.linalg.norm(v, axis=1)
    d = v / np.maximum(length, 1e-12)[:, None]
    anim.set(node, "position", "vector3", rows, 0.5 * (a + b) if mid else a)
    anim.set(node, "quaternion", "quaternion", rows, y_to(d))
    scale = np.ones((len(rows), 3))
    scale[:, 1] = np.maximum(length, 1e-6)
    anim.set(node, "scale", "vector3", rows, scale)
    return length


def add_actuators(vis: meshcat.Visualizer, anim: Animation, pts: Points) -> None:
    for name, start, end, radius in ACTUATORS:
        material = mg.MeshLambertMaterial(color=colour(COLORS[name]))
        for j, leg in enumerate(LEG_NAMES):
            node = f"{ROOT}/actuators/{name}_{leg}"
            vis[node].set_object(mg.Cylinder(1.0, radius), material)
            _along(anim, node, pts.rows, pts.legs[start][:, j], pts.legs[end][:, j],
                   mid=True)


def _support_runs(supp: np.ndarray) -> list[tuple[int, int]]:
    """(first row, row after the last) of every run of rows with the same supports."""
    change = np.flatnonzero(np.any(supp[1:] != supp[:-1], axis=1)) + 1
    starts = [0, *change.tolist()]
    return list(zip(starts, [*starts[1:], len(supp)], strict=True))


def _shown(runs: list[tuple[int, int]], last: int) -> tuple[list[int], list[bool]]:
    """Boolean keys: shown in each run (first row, row after the last), else hidden."""
    rows, values = [0], [False]
    for start, stop in runs:
        if start == 0:
            values[0] = True
        else:
            rows, values = rows + [start], values + [True]
        if stop <= last:
            rows, values = rows + [stop], values + [False]
    return rows, values


def add_crosses_and_polygons(vis: meshcat.Visualizer, anim: Animation, traj: Trajectory
                             ) -> None:
    """A cross on each supported foot, and the support polygon of every run of rows with
    the same supports (the supported feet do not move within one)."""
    last = len(traj) - 1
    arm = mg.Box([0.14, 0.014, 0.004])
    black = mg.MeshBasicMaterial(color=colour(COLORS["cross"]))
    for j, leg in enumerate(LEG_NAMES):
        node = f"{ROOT}/crosses/foot_{leg}"
        for k, turn in enumerate((np.pi / 4, -np.pi / 4)):
            vis[f"{node}/arm_{k}"].set_object(arm, black)
            vis[f"{node}/arm_{k}"].set_transform(tf.rotation_matrix(turn, [0.0, 0.0, 1.0]))
        runs = [(a, b) for a, b in _support_runs(traj.supp[:, j:j + 1]) if traj.supp[a, j]]
        anim.set(node, "visible", "boolean", *_shown(runs, last))
        rows, pos = [], []  # still while shown; moving to the next foothold while hidden
        for start, stop in runs:
            ends = [start] + ([stop] if stop <= last else [])
            rows += ends
            pos += [traj.feet_world[start, j] + (0.0, 0.0, LIFT)] * len(ends)
        anim.set(node, "position", "vector3", rows or [0],
                  np.array(pos or [traj.feet_world[0, j]]))
    fill = mg.MeshBasicMaterial(color=colour(COLORS["support"]), opacity=0.3,
                                transparent=True)
    line = mg.LineBasicMaterial(color=colour(COLORS["support"]))
    for k, (start, stop) in enumerate(_support_runs(traj.supp)):
        feet = traj.feet_world[start][traj.supp[start]]
        hull = support_hull(feet[:, :2])
        if len(hull) < 3:
            continue
        z = [feet[np.argmin(np.hypot(*(feet[:, :2] - p).T)), 2] + LIFT for p in hull]
        verts = np.column_stack([hull, z])
        fan = [[0, m, m + 1] for m in range(1, len(hull) - 1)]
        node = f"{ROOT}/support/run_{k}"
        vis[node].set_object(mg.TriangularMeshGeometry(verts, fan), fill)
        vis[f"{node}/outline"].set_object(
            mg.LineLoop(mg.PointsGeometry(verts.T.astype(np.float32)), line))
        anim.set(node, "visible", "boolean", *_shown([(start, stop)], last))


def add_com(vis: meshcat.Visualizer, anim: Animation, traj: Trajectory, pts: Points) -> None:
    """The centre of mass, and a plumb line from it to the mean height of the supported
    feet (where the support polygon is), ending in a disc."""
    magenta = mg.MeshLambertMaterial(color=colour(COLORS["com"]))
    vis[f"{ROOT}/com/ball"].set_object(mg.Sphere(0.035), magenta)
    anim.set(f"{ROOT}/com/ball", "position", "vector3", pts.rows, pts.com)
    feet, supp = traj.feet_world[pts.rows], traj.supp[pts.rows]
    ground = np.sum(feet[..., 2] * supp, axis=1) / np.maximum(supp.sum(axis=1), 1) + LIFT
    below = np.column_stack([pts.com[:, :2], ground])
    line = f"{ROOT}/com/plumb"
    vis[f"{line}/rod"].set_object(mg.Cylinder(1.0, 0.004), magenta)
    vis[f"{line}/rod"].set_transform(_rot_x_half_up())
    anim.set(line, "position", "vector3", pts.rows, below)
    scale = np.ones((len(pts.rows), 3))
    scale[:, 2] = np.maximum(pts.com[:, 2] - ground, 1e-6)
    anim.set(line, "scale", "vector3", pts.rows, scale)
    vis[f"{ROOT}/com/spot"].set_object(mg.Cylinder(0.003, 0.03), magenta)
    vis[f"{ROOT}/com/spot"].set_transform(_rot_x_half_up(0.0))
    anim.set(f"{ROOT}/com/spot", "position", "vector3", pts.rows, below)


def add_forces(vis: meshcat.Visualizer, anim: Animation, pts: Points,
               forces: np.ndarray) -> None:
    """An arrow from each foot along its ground force, :data:`FORCE_SCALE` long per newton;
    none where the force is below :data:`MIN_FORCE`."""
    red = mg.MeshLambertMaterial(color=colour(FORCE_COLOUR))
    for j, leg in enumerate(LEG_NAMES):
        node = f"{ROOT}/forces/foot_{leg}"
        # Thicker than a tibia, which a vertical force runs along.
        vis[f"{node}/shaft"].set_object(mg.Cylinder(0.85, 0.027), red)
        vis[f"{node}/shaft"].set_transform(tf.translation_matrix([0.0, 0.425, 0.0]))
        vis[f"{node}/head"].set_object(mg.Cylinder(0.15, radiusTop=0.0, radiusBottom=0.06),
                                       red)
        vis[f"{node}/head"].set_transform(tf.translation_matrix([0.0, 0.925, 0.0]))
        f = forces[pts.rows, j]
        foot = pts.legs["foot"][:, j]
        size = _along(anim, node, pts.rows, foot, foot + FORCE_SCALE * f, mid=False)
        anim.set(node, "visible", "boolean", pts.rows,
                  (size >= FORCE_SCALE * MIN_FORCE).tolist())


def _rot_x_half_up(shift: float = 0.5) -> np.ndarray:
    """+y turned onto +z, then moved ``shift`` up: a unit rod along y spans z 0..1."""
    m = np.array([[1.0, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 0], [0, 0, 0, 1]])
    m[2, 3] = shift
    return m
