"""The robot of ``models/ptinto.urdf`` in a recorded meshcat scene, through Pinocchio's
``MeshcatVisualizer``: it turns the URDF's visual geometry (body prism, femurs, tibias,
feet) into meshcat objects and names their nodes; each shown row's placements, from
Pinocchio's kinematics as the visualizer's ``display`` computes them, become animation keys.
"""

from __future__ import annotations

import tempfile
import warnings
from pathlib import Path

import meshcat
import numpy as np
import pinocchio as pin
from pinocchio.visualize import MeshcatVisualizer

from ptinto_opt.fileio import atomic_write_text
from ptinto_opt.robot.model import default_model
from ptinto_opt.robot.trajectory import Trajectory
from ptinto_opt.robot.urdf import BODY_MESH, URDF_PATH, build_body_obj, build_urdf
from ptinto_opt.show.record import ROOT, Animation

BODY_NODE = f"{ROOT}/visuals/body_0"  # the body prism's node: the camera follows it


class RobotScene:
    """The robot's visuals, loaded into the recording visualizer ``vis``."""

    def __init__(self, vis: meshcat.Visualizer):
        self.model = default_model()
        self.vis = vis
        with tempfile.TemporaryDirectory() as tmp:  # read until the objects are made
            urdf = URDF_PATH
            if not urdf.exists():  # installed without models/: the same files, generated
                urdf = Path(tmp) / URDF_PATH.name
                atomic_write_text(urdf, build_urdf())
                atomic_write_text(urdf.parent / BODY_MESH, build_body_obj())
            visual = pin.buildGeomFromUrdf(self.model.model, str(urdf),
                                           pin.GeometryType.VISUAL,
                                           package_dirs=[str(urdf.parent)])
            self.viz = MeshcatVisualizer(self.model.model, None, visual)
            with warnings.catch_warnings():
                warnings.simplefilter("error", UserWarning)  # a visual it cannot draw: a bug
                self.viz.initViewer(viewer=vis)
                self.viz.loadViewerModel(rootNodeName=ROOT)
        self.visual = visual
        self.nodes = [self.viz.getViewerNodeName(g, pin.GeometryType.VISUAL)
                      for g in visual.geometryObjects]

    def placements(self, traj: Trajectory, rows: np.ndarray
                   ) -> tuple[np.ndarray, np.ndarray]:
        """World positions (n, k, 3) and quaternions [x, y, z, w] (n, k, 4) of the k
        visuals at each of ``rows``."""
        model, data = self.viz.model, self.viz.data
        vdata = self.viz.visual_data
        pos = np.empty((len(rows), len(self.nodes), 3))
        quat = np.empty((len(rows), len(self.nodes), 4))
        for n, r in enumerate(rows.tolist()):
            q = self.model.configuration(traj.body_pos[r], traj.body_rot[r], traj.angles[r])
            pin.forwardKinematics(model, data, q)
            pin.updateGeometryPlacements(model, data, self.visual, vdata)
            for k, placement in enumerate(vdata.oMg):
                pos[n, k] = placement.translation
                quat[n, k] = pin.Quaternion(placement.rotation).coeffs()  # x, y, z, w
        return pos, quat

    def animate(self, anim: Animation, traj: Trajectory, rows: np.ndarray) -> None:
        """Key every visual's placement at each of ``rows``."""
        pos, quat = self.placements(traj, rows)
        for k, (node, g) in enumerate(zip(self.nodes, self.visual.geometryObjects,
                                          strict=True)):
            if not np.allclose(g.meshScale, 1.0):
                raise ValueError(f"{g.name}: a scaled visual (the URDF has none)")
            anim.set(node, "position", "vector3", rows, pos[:, k])
            anim.set(node, "quaternion", "quaternion", rows, quat[:, k])
