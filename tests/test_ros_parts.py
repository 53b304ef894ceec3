"""The parts of the MCAP export, each on its own: the URDF's joint tree, the ROS 2 message
records, and the summary's metadata."""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET

import numpy as np

from ptinto_opt.robot.urdf import URDF_PATH
from ptinto_opt.ros.mcap import metadata_of, robot_description
from ptinto_opt.ros.messages import header, stamp
from ptinto_opt.ros.urdftree import base_link, link_poses, movable, parse_joints


def test_the_joint_tree_is_the_urdfs():
    text = robot_description()
    joints = parse_joints(text)
    root = ET.fromstring(URDF_PATH.read_text())
    revolute = [j.get("name") for j in root.iter("joint") if j.get("type") == "revolute"]
    assert [j.name for j in movable(joints)] == revolute and len(revolute) == 18
    children = {j.child for j in joints}
    assert base_link(joints) not in children  # the root of the tree
    assert base_link(joints) in {j.parent for j in joints}


def test_link_poses_move_with_the_base():
    joints = parse_joints(robot_description())
    q = {j.name: np.array([0.1]) for j in movable(joints)}
    eye = np.eye(3)[None]
    rest = link_poses(joints, np.zeros((1, 3)), eye, q)
    moved = link_poses(joints, np.array([[1.0, 2.0, 3.0]]), eye, q)
    assert len(rest) == len(joints) + 1  # every link, the base's included
    for name, (pos, rot) in rest.items():
        np.testing.assert_allclose(moved[name][0], pos + (1.0, 2.0, 3.0), atol=1e-12)
        np.testing.assert_allclose(moved[name][1], rot, atol=1e-12)


def test_stamps_split_nanoseconds_and_headers_name_their_frame():
    assert stamp(1_500_000_001) == {"sec": 1, "nanosec": 500_000_001}
    assert header(2_000_000_000, "world") == {"stamp": {"sec": 2, "nanosec": 0},
                                              "frame_id": "world"}


def test_metadata_keeps_strings_and_writes_the_rest_as_json():
    record = {"status": "reached", "paces": 8, "route": [[0.0, 1.5], [2.0, 1.5]]}
    meta = metadata_of(record)
    assert meta["status"] == "reached" and json.loads(meta["paces"]) == 8
    assert json.loads(meta["route"]) == record["route"]
