"""CasADi kinematics and centre of mass built by walking the loaded Pinocchio model.

Angles are the 18 joint angles leg-major [rad]; the body pose is Ol (3) and B (3x3, local
axes as columns); points come back as 3x6, one column per leg (docs/optimiser.md).
"""

from __future__ import annotations

from collections.abc import Callable

import casadi as ca
import numpy as np

from ptinto_opt.robot.geometry import LEG_NAMES
from ptinto_opt.robot.model import FRAME_KINDS, RobotModel, default_model

#: Order of the outputs of :attr:`SymbolicKinematics.frames_local` / ``frames_world``.
FRAME_OUTPUTS = ("foot", "knee", "v2", "s", "t")

Transform = tuple[ca.SX, ca.SX]  # (rotation 3x3, translation 3x1)

_AXES = {"JointModelRX": (1.0, 0.0, 0.0), "JointModelRY": (0.0, 1.0, 0.0),
         "JointModelRZ": (0.0, 0.0, 1.0)}


def rot_rpy(roll, pitch, yaw):
    """Rotation matrix from roll, pitch, yaw [rad]: ``Rz(yaw) @ Ry(pitch) @ Rx(roll)``.

    The same convention as ``pinocchio.rpy.rpyToMatrix(roll, pitch, yaw)`` (extrinsic x, y,
    z rotations; intrinsic z-y'-x''). Used as the body's B (columns = local axes in the
    world). Accepts floats, SX or MX scalars; returns a 3x3 casadi matrix.
    """
    cr, sr = ca.cos(roll), ca.sin(roll)
    cp, sp = ca.cos(pitch), ca.sin(pitch)
    cy, sy = ca.cos(yaw), ca.sin(yaw)
    return ca.vertcat(
        ca.horzcat(cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr),
        ca.horzcat(sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr),
        ca.horzcat(-sp, cp * sr, cp * cr),
    )


def _axis_rotation(axis: np.ndarray, angle: ca.SX) -> ca.SX:
    """Rotation by ``angle`` [rad] about the unit ``axis`` (Rodrigues), 3x3."""
    c, s = ca.cos(angle), ca.sin(angle)
    ax, ay, az = (float(a) for a in axis)
    k = ca.DM([[0.0, -az, ay], [az, 0.0, -ax], [-ay, ax, 0.0]])
    k2 = ca.DM(np.outer(axis, axis) - np.eye(3))  # K @ K for a unit axis
    return ca.DM.eye(3) + s * k + (1.0 - c) * k2


class SymbolicKinematics:
    """CasADi forward kinematics and centre of mass of a :class:`RobotModel`.

    Attributes (``casadi.Function``):
        frames_local: ``angles18 -> (foot, knee, v2, s, t)``, each 3x6, local frame [m].
        frames_world: ``(body_pos 3, body_rot 3x3, angles18) -> (foot, knee, v2, s, t)``,
            each 3x6, world frame [m].
        com_local: ``angles18 -> com`` 3x1, local frame [m].
        com_world: ``(body_pos, body_rot, angles18) -> com`` 3x1, world frame [m].
        total_mass: sum of the model's masses [kg].
    """

    def __init__(self, robot: RobotModel | None = None):
        self.robot = robot if robot is not None else default_model()
        model = self.robot.model
        self._model = model
        # idx_q of each leg angle -> its slot in angles18 (leg-major).
        self._slot = {int(q): n for n, q in enumerate(self.robot.angle_q_index.reshape(-1))}
        self._axes: dict[int, np.ndarray] = {}
        self._root: int | None = None
        for i in range(1, model.njoints):
            joint = model.joints[i]
            name = joint.shortname()
            if name == "JointModelFreeFlyer":
                if model.parents[i] != 0 or self._root is not None:
                    raise NotImplementedError("only one free flyer, at the root")
                self._root = i
            elif name in _AXES:
                self._axes[i] = np.array(_AXES[name])
            elif name == "JointModelRevoluteUnaligned":
                axis = np.asarray(joint.extract().axis, dtype=float)
                self._axes[i] = axis / np.linalg.norm(axis)
            else:
                raise NotImplementedError(f"joint type {name} ({model.names[i]})")
            if name != "JointModelFreeFlyer" and joint.idx_q not in self._slot:
                raise ValueError(f"joint {model.names[i]} is not one of the leg angles")
        if self._root is None:
            raise ValueError("the model has no free-flyer root")
        self.total_mass = float(sum(model.inertias[i].mass for i in range(1, model.njoints)))

        angles = ca.SX.sym("angles18", 18)
        pos = ca.SX.sym("body_pos", 3)
        rot = ca.SX.sym("body_rot", 3, 3)
        identity = (ca.SX.eye(3), ca.SX.zeros(3, 1))
        ins_w, names_w = [pos, rot, angles], ["body_pos", "body_rot", "angles18"]

        placements = self._walk(identity, lambda q: angles[self._slot[q]])
        self.frames_local = ca.Function(
            "frames_local", [angles], self._frames(placements), ["angles18"],
            list(FRAME_OUTPUTS))
        self.com_local = ca.Function(
            "com_local", [angles], [self._com(placements)], ["angles18"], ["com"])

        placements = self._walk((rot, pos), lambda q: angles[self._slot[q]])
        self.frames_world = ca.Function(
            "frames_world", ins_w, self._frames(placements), names_w, list(FRAME_OUTPUTS))
        self.com_world = ca.Function(
            "com_world", ins_w, [self._com(placements)], names_w, ["com"])

        self._leg_frames: list[ca.Function] = []
        self._leg_foot: list[ca.Function] = []
        for j, leg in enumerate(LEG_NAMES):
            a = ca.SX.sym(f"angles_{leg}", 3)
            slots = {3 * j + k: a[k] for k in range(3)}
            cache: dict[int, Transform] = {0: identity}
            pts = [self._frame_point(self.robot.frame_ids[kind][j], cache, identity,
                                     lambda q, slots=slots: slots[self._slot[q]])
                   for kind in FRAME_OUTPUTS]
            self._leg_frames.append(ca.Function(
                f"leg_frames_local_{leg}", [a], pts, ["angles"], list(FRAME_OUTPUTS)))
            self._leg_foot.append(ca.Function(
                f"leg_foot_local_{leg}", [a], [pts[0]], ["angles"], ["foot"]))

    # ----------------------------------------------------------------- the walk
    def _joint(self, i: int, cache: dict[int, Transform], root: Transform,
               angle_of: Callable[[int], ca.SX]) -> Transform:
        """oMi of joint ``i``, composing from the root; memoised in ``cache``."""
        if i in cache:
            return cache[i]
        m = self._model
        rp, tp = self._joint(int(m.parents[i]), cache, root, angle_of)
        place = m.jointPlacements[i]
        r = ca.mtimes(rp, ca.DM(place.rotation))
        t = tp + ca.mtimes(rp, ca.DM(place.translation))
        if i == self._root:  # free flyer: its motion is the body pose
            t = t + ca.mtimes(r, root[1])
            r = ca.mtimes(r, root[0])
        else:
            r = ca.mtimes(r, _axis_rotation(self._axes[i], angle_of(self._model.joints[i].idx_q)))
        cache[i] = (r, t)
        return r, t

    def _walk(self, root: Transform, angle_of: Callable[[int], ca.SX]) -> dict[int, Transform]:
        cache: dict[int, Transform] = {0: (ca.SX.eye(3), ca.SX.zeros(3, 1))}
        for i in range(1, self._model.njoints):
            self._joint(i, cache, root, angle_of)
        return cache

    def _frame_point(self, frame_id: int, cache: dict[int, Transform], root: Transform,
                     angle_of: Callable[[int], ca.SX]) -> ca.SX:
        frame = self._model.frames[frame_id]
        r, t = self._joint(int(frame.parentJoint), cache, root, angle_of)
        return t + ca.mtimes(r, ca.DM(frame.placement.translation))

    def _frames(self, placements: dict[int, Transform]) -> list[ca.SX]:
        assert set(FRAME_OUTPUTS) <= set(FRAME_KINDS)
        return [ca.horzcat(*[self._frame_point(fid, placements, None, None)
                             for fid in self.robot.frame_ids[kind]])
                for kind in FRAME_OUTPUTS]

    def _com(self, placements: dict[int, Transform]) -> ca.SX:
        m = self._model
        acc = ca.SX.zeros(3, 1)
        for i in range(1, m.njoints):
            inertia = m.inertias[i]
            if inertia.mass == 0.0:
                continue
            r, t = placements[i]
            acc += inertia.mass * (t + ca.mtimes(r, ca.DM(inertia.lever)))
        return acc / self.total_mass

    # ------------------------------------------------------------- per leg
    def leg_foot_local(self, j: int) -> ca.Function:
        """Leg ``j`` (0-based): ``angles (A1, A2, A3) [rad] -> foot`` 3x1, local frame [m]."""
        return self._leg_foot[j]

    def leg_frames_local(self, j: int) -> ca.Function:
        """Leg ``j`` (0-based): ``angles 3 [rad] -> (foot, knee, v2, s, t)``, each 3x1 [m]."""
        return self._leg_frames[j]
