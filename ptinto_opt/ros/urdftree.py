"""The joint tree of a URDF (``models/ptinto.urdf``): joints, their fixed origins and axes,
and the transforms they make for given joint values, as ``robot_state_publisher`` computes
them (metres, radians)."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass

import numpy as np

from ptinto_opt.errors import PtintoError
from ptinto_opt.robot.frames import axis_angle_rot, rot_rpy


@dataclass(frozen=True)
class UrdfJoint:
    """One URDF joint.

    Attributes:
        name: the joint's name.
        kind: ``revolute``, ``continuous``, ``fixed``, ... as the URDF says.
        parent: the parent link's name.
        child: the child link's name.
        xyz: the origin's translation in the parent link's frame [m], (3,).
        rot: the origin's rotation (from its rpy) [-], (3, 3).
        axis: the unit joint axis in the joint frame, (3,).
    """

    name: str
    kind: str
    parent: str
    child: str
    xyz: np.ndarray
    rot: np.ndarray
    axis: np.ndarray

    def transform(self, q: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        """The child link's frame in the parent's at joint value ``q`` [rad].

        Returns:
            (translation [m] (3,), rotation (3, 3)): child coordinates to parent ones.
        """
        if self.kind in ("revolute", "continuous"):
            return self.xyz, self.rot @ axis_angle_rot(self.axis, q)
        return self.xyz, self.rot


def _floats(text: str | None, default: tuple[float, float, float]) -> np.ndarray:
    return np.array([float(v) for v in text.split()] if text else default, dtype=float)


def parse_joints(urdf_text: str) -> tuple[UrdfJoint, ...]:
    """The joints of a URDF, in document order.

    Args:
        urdf_text: the URDF's XML.

    Returns:
        One :class:`UrdfJoint` per ``<joint>``.
    """
    try:
        root = ET.fromstring(urdf_text)
    except ET.ParseError as exc:
        raise PtintoError(f"the robot's URDF is not XML ({exc})") from None
    joints = []
    for el in root.findall("joint"):
        origin = el.find("origin")
        axis = el.find("axis")
        xyz = _floats(None if origin is None else origin.get("xyz"), (0.0, 0.0, 0.0))
        rpy = _floats(None if origin is None else origin.get("rpy"), (0.0, 0.0, 0.0))
        ax = _floats(None if axis is None else axis.get("xyz"), (1.0, 0.0, 0.0))
        joints.append(UrdfJoint(el.get("name", ""), el.get("type", ""),
                                el.find("parent").get("link", ""),
                                el.find("child").get("link", ""), xyz,
                                rot_rpy(rpy[0], rpy[1], rpy[2]), ax / np.linalg.norm(ax)))
    return tuple(joints)


def base_link(joints: tuple[UrdfJoint, ...]) -> str:
    """The root link: a parent that is no joint's child."""
    children = {j.child for j in joints}
    roots = sorted({j.parent for j in joints} - children)
    if len(roots) != 1:
        raise PtintoError(f"the robot's URDF has {len(roots)} root links, expected one")
    return roots[0]


def movable(joints: tuple[UrdfJoint, ...]) -> tuple[UrdfJoint, ...]:
    """The joints that take a value (everything but ``fixed``), in document order."""
    return tuple(j for j in joints if j.kind != "fixed")


def link_poses(joints: tuple[UrdfJoint, ...], base_pos: np.ndarray, base_rot: np.ndarray,
               values: dict[str, np.ndarray]) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Every link's pose in the world, for N states at once.

    Args:
        joints: the URDF's joints (:func:`parse_joints`).
        base_pos: the base link's origin in the world [m], (N, 3).
        base_rot: the base link's axes in the world, (N, 3, 3).
        values: each movable joint's values [rad], (N,) each.

    Returns:
        For each link, (origin [m] (N, 3), axes (N, 3, 3)) in the world.
    """
    poses = {base_link(joints): (np.asarray(base_pos, float), np.asarray(base_rot, float))}
    pending = list(joints)
    while pending:
        ready = [j for j in pending if j.parent in poses]
        if not ready:
            raise PtintoError("the robot's URDF has joints not connected to its root link")
        for j in ready:
            p, r = poses[j.parent]
            xyz, rot = j.transform(values[j.name] if j.kind != "fixed" else 0.0)
            poses[j.child] = (p + np.einsum("nij,j->ni", r, xyz), r @ rot)
            pending.remove(j)
    return poses
