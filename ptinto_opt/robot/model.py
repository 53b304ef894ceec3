"""The robot model on Pinocchio: configuration layout, frames, centre of mass.

:class:`RobotModel` loads ``models/ptinto.urdf`` with a free-flyer base. The closed-form
leg geometry of :mod:`ptinto_opt.robot.geometry` is what the planners use in their inner loops;
the tests check it against this model's frame placements.
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

import numpy as np
import pinocchio as pin

from ptinto_opt.robot.frames import quat_from_rot
from ptinto_opt.robot.geometry import LEG_NAMES, PTINTO, RobotGeometry, leg_points_local
from ptinto_opt.robot.urdf import URDF_PATH, build_urdf

FRAME_KINDS = ("v2", "knee", "s", "t", "foot")


class RobotModel:
    """PTinto as a Pinocchio model with a free-flyer base.

    Attributes:
        model: the ``pinocchio.Model``.
        geometry: the :class:`RobotGeometry` the URDF was generated from.
        angle_q_index: index into q of each (leg, angle), shape (6, 3).
    """

    def __init__(self, urdf_path: Path | None = URDF_PATH, geo: RobotGeometry = PTINTO):
        root = pin.JointModelFreeFlyer()
        if urdf_path is not None and Path(urdf_path).exists():
            self.model = pin.buildModelFromUrdf(str(urdf_path), root)
        else:  # installed without the repository's models/: the same text, generated
            self.model = pin.buildModelFromXML(build_urdf(geo), root)
        self.geometry = geo
        self.data = self.model.createData()
        self.angle_q_index = np.array(
            [[self.model.joints[self.model.getJointId(f"a{k}_{leg}")].idx_q
              for k in (1, 2, 3)] for leg in LEG_NAMES]
        )
        self.frame_ids = {
            kind: [self.model.getFrameId(f"{kind}_{leg}") for leg in LEG_NAMES]
            for kind in FRAME_KINDS
        }

    def configuration(self, body_pos: np.ndarray, body_rot: np.ndarray,
                      angles: np.ndarray) -> np.ndarray:
        """Pinocchio q from the body pose (position [m], rotation B) and angles [rad]."""
        q = np.zeros(self.model.nq)
        q[:3] = body_pos
        q[3:7] = quat_from_rot(body_rot)[[1, 2, 3, 0]]  # Pinocchio's order: x, y, z, w
        q[self.angle_q_index] = angles
        return q

    def frames_world(self, q: np.ndarray) -> dict[str, np.ndarray]:
        """World positions of every named leg frame, {kind: (6, 3)} [m]."""
        pin.framesForwardKinematics(self.model, self.data, q)
        return {
            kind: np.array([self.data.oMf[i].translation for i in ids])
            for kind, ids in self.frame_ids.items()
        }

    def com_world(self, q: np.ndarray) -> np.ndarray:
        """Centre of mass in the world [m], shape (3,)."""
        return np.array(pin.centerOfMass(self.model, self.data, q))


@lru_cache(maxsize=1)
def default_model() -> RobotModel:
    """The shared model of ``models/ptinto.urdf`` (loaded once per process)."""
    return RobotModel()


def com_local(angles: np.ndarray, geo: RobotGeometry = PTINTO) -> np.ndarray:
    """Centre of mass in the local frame from the angles, shape (..., 3) [m].

    Closed form of what :meth:`RobotModel.com_world` computes (uniform femur and tibia,
    body mass at the centre); vectorised for the planners and the checker.
    """
    return com_from_points(leg_points_local(angles, geo), geo)


def com_from_points(pts, geo: RobotGeometry = PTINTO) -> np.ndarray:
    """Centre of mass in the local frame from already computed leg points, (..., 3) [m]."""
    return pts.mass_moment(geo.femur_mass, geo.tibia_mass) / geo.total_mass
