"""The ROS 2 messages of one trajectory, as the dictionaries ``mcap-ros2-support`` encodes
(field names as in :mod:`ptinto_opt.ros.ros2_msgs`).

Frames follow REP 103/105: ``world`` is the fixed frame (PTINTO.md section 2's global
frame, Z up), the URDF's root link (``body``) moves in it, and every other link hangs from
it by the URDF's joints. Metres, radians, quaternions (x, y, z, w); stamps are the CSV's
``t_s`` in nanoseconds.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

from ptinto_opt.errors import PtintoError
from ptinto_opt.robot.frames import quat_from_rot
from ptinto_opt.robot.trajectory import Trajectory
from ptinto_opt.ros.urdftree import UrdfJoint, base_link, link_poses, movable
from ptinto_opt.terrain.ground import BLOCK, Terrain

WORLD = "world"  # the fixed frame
TERRAIN_RGBA = (0.55, 0.47, 0.37, 1.0)  # every block (the terrain has no no-foothold mark)
FOOTHOLD_RGBA = (0.95, 0.45, 0.1, 1.0)
FLOOR_SLAB_M = 0.02  # blocks are drawn from this far below Z = 0, so 0 cm ones show
FOOTHOLD_THICKNESS_M = 0.01
CUBE, CUBE_LIST = 1, 6  # visualization_msgs/Marker types
NS_PER_S = 1_000_000_000
JOINT_NAME = re.compile(r"a([123])_([1-6])")  # the URDF's joint aK_J is angle AK of leg J


@dataclass(frozen=True)
class Frames:
    """What the messages of a trajectory are built from.

    Attributes:
        traj: the states, (N rows).
        stamps_ns: each row's ``t_s`` [ns], (N,) int.
        joints: the URDF's joints.
        names: the movable joints' names, in URDF order (the 18 angles).
        positions: each row's values of those joints [rad], (N, len(names)).
    """

    traj: Trajectory
    stamps_ns: np.ndarray
    joints: tuple[UrdfJoint, ...]
    names: tuple[str, ...]
    positions: np.ndarray

    @property
    def base(self) -> str:
        """The URDF's root link, the frame of the body pose."""
        return base_link(self.joints)


def frames_of(traj: Trajectory, t_s: np.ndarray, joints: tuple[UrdfJoint, ...]) -> Frames:
    """The :class:`Frames` of ``traj`` stamped ``t_s`` [s]: joint ``aK_J`` of the URDF
    takes angle AK of leg J (its value IS the angle, PTINTO.md section 1)."""
    names = tuple(j.name for j in movable(joints))
    cols = []
    for name in names:
        m = JOINT_NAME.fullmatch(name)
        if m is None:
            raise PtintoError(f"the robot's URDF has a joint {name!r}, not one of PTinto's "
                              "a1_J, a2_J, a3_J (J = 1..6)")
        cols.append(traj.angles[:, int(m.group(2)) - 1, int(m.group(1)) - 1])
    stamps = np.round(np.asarray(t_s, dtype=float) * NS_PER_S).astype(np.int64)
    return Frames(traj, stamps, joints, names, np.stack(cols, axis=1))


def stamp(ns: int) -> dict:
    """builtin_interfaces/Time of ``ns`` nanoseconds."""
    sec, nanosec = divmod(int(ns), NS_PER_S)
    return {"sec": sec, "nanosec": nanosec}


def header(ns: int, frame: str) -> dict:
    """std_msgs/Header."""
    return {"stamp": stamp(ns), "frame_id": frame}


def _vec(v) -> dict:
    return {"x": float(v[0]), "y": float(v[1]), "z": float(v[2])}


def _quat(q) -> dict:
    """geometry_msgs/Quaternion of a quaternion (w, x, y, z)."""
    return {"x": float(q[1]), "y": float(q[2]), "z": float(q[3]), "w": float(q[0])}


def _rgba(c) -> dict:
    return {"r": c[0], "g": c[1], "b": c[2], "a": c[3]}


def _transform(ns: int, parent: str, child: str, xyz, q) -> dict:
    """geometry_msgs/TransformStamped: ``child``'s frame in ``parent``'s, at ``xyz`` [m]
    turned by the quaternion ``q`` (w, x, y, z)."""
    return {"header": header(ns, parent), "child_frame_id": child,
            "transform": {"translation": _vec(xyz), "rotation": _quat(q)}}


def joint_states(f: Frames) -> list[dict]:
    """sensor_msgs/JointState of every row: the movable joints' angles [rad]."""
    return [{"header": header(ns, ""), "name": list(f.names), "position": pos,
             "velocity": [], "effort": []}
            for ns, pos in zip(f.stamps_ns.tolist(), f.positions.tolist(), strict=True)]


def tf_messages(f: Frames) -> list[dict]:
    """tf2_msgs/TFMessage of every row: world -> base link from the body pose, then each
    movable joint's parent -> child link at the row's angle (what robot_state_publisher
    would publish from /joint_states)."""
    traj = f.traj
    moving = movable(f.joints)
    per_joint = [(xyz.tolist(), quat_from_rot(rot).tolist())
                 for xyz, rot in (j.transform(f.positions[:, k]) for k, j in enumerate(moving))]
    body_q = quat_from_rot(traj.body_rot).tolist()
    body_p = traj.body_pos.tolist()
    out = []
    for i, ns in enumerate(f.stamps_ns.tolist()):
        tfs = [_transform(ns, WORLD, f.base, body_p[i], body_q[i])]
        tfs += [_transform(ns, j.parent, j.child, xyz, q[i])
                for j, (xyz, q) in zip(moving, per_joint, strict=True)]
        out.append({"transforms": tfs})
    return out


def tf_static(f: Frames) -> dict:
    """tf2_msgs/TFMessage of the URDF's fixed joints (stamped at the first row)."""
    ns = int(f.stamps_ns[0])
    fixed = [j for j in f.joints if j.kind == "fixed"]
    return {"transforms": [_transform(ns, j.parent, j.child, j.xyz,
                                      quat_from_rot(j.rot).reshape(4))
                           for j in fixed]}


def _marker(ns: int, space: str, ident: int, kind: int, pose: dict, scale, rgba,
            points: list[dict] | None = None) -> dict:
    return {"header": header(ns, WORLD), "ns": space, "id": ident, "type": kind,
            "action": 0, "pose": pose, "scale": _vec(scale), "color": _rgba(rgba),
            "lifetime": {"sec": 0, "nanosec": 0}, "frame_locked": False,
            "points": points or [], "colors": [], "texture_resource": "",
            "texture": {"header": header(0, ""), "format": "", "data": b""},
            "uv_coordinates": [], "text": "", "mesh_resource": "",
            "mesh_file": {"filename": "", "data": b""}, "mesh_use_embedded_materials": False}


_IDENTITY = {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}


def terrain_markers(terrain: Terrain, ns: int) -> dict:
    """visualization_msgs/MarkerArray: every block of the grid a cube, from
    :data:`FLOOR_SLAB_M` below Z = 0 to its top [m] (ids row-major: i * cols + j)."""
    rows, cols = terrain.heights_cm.shape
    markers = []
    for i in range(rows):
        for j in range(cols):
            top = float(terrain.heights[i, j])
            centre = ((i + 0.5) * BLOCK, (j + 0.5) * BLOCK, (top - FLOOR_SLAB_M) / 2)
            markers.append(_marker(ns, "terrain", i * cols + j, CUBE,
                                   {"position": _vec(centre), "orientation": _IDENTITY},
                                   (BLOCK, BLOCK, top + FLOOR_SLAB_M), TERRAIN_RGBA))
    return {"markers": markers}


def footholds(f: Frames, half_width: float) -> tuple[dict, int]:
    """visualization_msgs/MarkerArray: one CUBE_LIST per pace (id = the pace) of the
    footprints (``half_width`` [m]) of the feet supported in that pace, each place once
    (to 0.1 mm); and how many footholds it shows in all."""
    traj = f.traj
    ns = int(f.stamps_ns[0])
    markers, total = [], 0
    for pace in np.unique(traj.pace).tolist():
        rows = traj.pace == pace
        feet = traj.feet_world[rows][traj.supp[rows]]  # (k, 3)
        places = np.unique(np.round(feet, 4), axis=0)
        total += len(places)
        pts = [_vec(p + (0.0, 0.0, FOOTHOLD_THICKNESS_M / 2)) for p in places]
        markers.append(_marker(ns, "footholds", int(pace), CUBE_LIST,
                               {"position": _vec((0, 0, 0)), "orientation": _IDENTITY},
                               (2 * half_width, 2 * half_width, FOOTHOLD_THICKNESS_M),
                               FOOTHOLD_RGBA, pts))
    return {"markers": markers}, total


def body_path(f: Frames) -> dict:
    """nav_msgs/Path of the body pose of every row (stamped at the first row)."""
    traj = f.traj
    quats = quat_from_rot(traj.body_rot)
    poses = [{"header": header(ns, WORLD), "pose": {"position": _vec(p),
                                                    "orientation": _quat(q)}}
             for ns, p, q in zip(f.stamps_ns.tolist(), traj.body_pos.tolist(),
                                 quats.tolist(), strict=True)]
    return {"header": header(int(f.stamps_ns[0]), WORLD), "poses": poses}


def joint_trajectory(f: Frames) -> dict:
    """trajectory_msgs/JointTrajectory: every row a point, its time from the first row's
    stamp."""
    t0 = int(f.stamps_ns[0])
    points = []
    for ns, pos in zip(f.stamps_ns.tolist(), f.positions.tolist(), strict=True):
        sec, nanosec = divmod(ns - t0, NS_PER_S)
        points.append({"positions": pos, "velocities": [], "accelerations": [], "effort": [],
                       "time_from_start": {"sec": sec, "nanosec": nanosec}})
    return {"header": header(t0, ""), "joint_names": list(f.names), "points": points}


def foot_wrenches(f: Frames, foot_links: tuple[str, ...]) -> list[list[dict]]:
    """geometry_msgs/WrenchStamped of every row, one per foot: the ground's force on the
    foot (PTINTO.md section 8) [N] in the foot link's frame, at its origin (torque 0)."""
    traj = f.traj
    values = {name: f.positions[:, k] for k, name in enumerate(f.names)}
    poses = link_poses(f.joints, traj.body_pos, traj.body_rot, values)
    local = [np.einsum("nji,nj->ni", poses[link][1], traj.foot_force[:, j])
             for j, link in enumerate(foot_links)]
    zero = {"x": 0.0, "y": 0.0, "z": 0.0}
    return [[{"header": header(ns, link), "wrench": {"force": _vec(local[j][i]),
                                                     "torque": zero}}
             for j, link in enumerate(foot_links)]
            for i, ns in enumerate(f.stamps_ns.tolist())]
