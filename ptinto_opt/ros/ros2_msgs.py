"""The ROS 2 message definitions the MCAP export writes, as ``.msg`` text.

Each entry is the definition of ROS 2 Jazzy (``ros2/common_interfaces``,
``ros2/rcl_interfaces``, ``ros2/geometry2``; the fields are the same in Humble and Rolling)
with its fields, constants and defaults in their order and the comments left out: CDR
encodes fields in order, so a reader decoding with the ROS 2 packages' own definitions
reads what these describe. :func:`schema_text` gives a type's definition followed by its
dependencies in the format rosbag2 writes into MCAP schemas (each after a line of 80 ``=``
and ``MSG: pkg/Type``); :func:`schema_name` the schema name (``pkg/msg/Type``).
"""

from __future__ import annotations

import re

DEFINITIONS: dict[str, str] = {
    "builtin_interfaces/Time": "int32 sec\nuint32 nanosec\n",
    "builtin_interfaces/Duration": "int32 sec\nuint32 nanosec\n",
    "std_msgs/Header": "builtin_interfaces/Time stamp\nstring frame_id\n",
    "std_msgs/String": "string data\n",
    "std_msgs/ColorRGBA": "float32 r\nfloat32 g\nfloat32 b\nfloat32 a\n",
    "geometry_msgs/Point": "float64 x\nfloat64 y\nfloat64 z\n",
    "geometry_msgs/Vector3": "float64 x\nfloat64 y\nfloat64 z\n",
    "geometry_msgs/Quaternion": "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n",
    "geometry_msgs/Pose": "Point position\nQuaternion orientation\n",
    "geometry_msgs/PoseStamped": "std_msgs/Header header\nPose pose\n",
    "geometry_msgs/Transform": "Vector3 translation\nQuaternion rotation\n",
    "geometry_msgs/TransformStamped": (
        "std_msgs/Header header\nstring child_frame_id\nTransform transform\n"),
    "geometry_msgs/Wrench": "Vector3  force\nVector3  torque\n",
    "geometry_msgs/WrenchStamped": "std_msgs/Header header\nWrench wrench\n",
    "sensor_msgs/JointState": (
        "std_msgs/Header header\n\nstring[] name\nfloat64[] position\nfloat64[] velocity\n"
        "float64[] effort\n"),
    "sensor_msgs/CompressedImage": "std_msgs/Header header\n\nstring format\n\nuint8[] data\n",
    "tf2_msgs/TFMessage": "geometry_msgs/TransformStamped[] transforms\n",
    "nav_msgs/Path": "std_msgs/Header header\n\ngeometry_msgs/PoseStamped[] poses\n",
    "trajectory_msgs/JointTrajectoryPoint": (
        "float64[] positions\nfloat64[] velocities\nfloat64[] accelerations\n"
        "float64[] effort\nbuiltin_interfaces/Duration time_from_start\n"),
    "trajectory_msgs/JointTrajectory": (
        "std_msgs/Header header\n\nstring[] joint_names\n\nJointTrajectoryPoint[] points\n"),
    "visualization_msgs/UVCoordinate": "float32 u\nfloat32 v\n",
    "visualization_msgs/MeshFile": "string filename\n\nuint8[] data\n",
    "visualization_msgs/Marker": (
        "int32 ARROW=0\nint32 CUBE=1\nint32 SPHERE=2\nint32 CYLINDER=3\nint32 LINE_STRIP=4\n"
        "int32 LINE_LIST=5\nint32 CUBE_LIST=6\nint32 SPHERE_LIST=7\nint32 POINTS=8\n"
        "int32 TEXT_VIEW_FACING=9\nint32 MESH_RESOURCE=10\nint32 TRIANGLE_LIST=11\n"
        "int32 ARROW_STRIP=12\n\n"
        "int32 ADD=0\nint32 MODIFY=0\nint32 DELETE=2\nint32 DELETEALL=3\n\n"
        "std_msgs/Header header\nstring ns\nint32 id\nint32 type\nint32 action\n"
        "geometry_msgs/Pose pose\ngeometry_msgs/Vector3 scale\nstd_msgs/ColorRGBA color\n"
        "builtin_interfaces/Duration lifetime\nbool frame_locked\n\n"
        "geometry_msgs/Point[] points\nstd_msgs/ColorRGBA[] colors\n\n"
        "string texture_resource\nsensor_msgs/CompressedImage texture\n"
        "UVCoordinate[] uv_coordinates\n\nstring text\n\n"
        "string mesh_resource\nMeshFile mesh_file\nbool mesh_use_embedded_materials\n"),
    "visualization_msgs/MarkerArray": "Marker[] markers\n",
}

SEPARATOR = "=" * 80
PRIMITIVES = frozenset({
    "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16",
    "int32", "uint32", "int64", "uint64", "string", "wstring",
})
_ARRAY = re.compile(r"\[[^\]]*\]$")
_BOUNDED = re.compile(r"^(w?string)<=\d+$")


def field_types(name: str) -> list[str]:
    """The message types (``pkg/Type``) of ``name``'s fields, in order, each once; a type
    without a package is ``name``'s package's, as ROS 2 resolves it.

    Args:
        name: a key of :data:`DEFINITIONS`.

    Returns:
        The field types that are messages (primitives left out).
    """
    package = name.split("/")[0]
    found: list[str] = []
    for line in DEFINITIONS[name].splitlines():
        words = line.split("#")[0].split()
        if len(words) < 2 or "=" in words[1]:  # blank, or a constant
            continue
        base = _BOUNDED.sub(r"\1", _ARRAY.sub("", words[0]))
        if base in PRIMITIVES:
            continue
        full = base if "/" in base else f"{package}/{base}"
        if full not in found:
            found.append(full)
    return found


def dependencies(name: str) -> list[str]:
    """Every message type ``name`` depends on, depth first in field order, each once."""
    seen: list[str] = []

    def visit(t: str) -> None:
        for dep in field_types(t):
            if dep not in seen:
                seen.append(dep)
                visit(dep)

    visit(name)
    return seen


def schema_text(name: str) -> str:
    """The MCAP schema text of ``name``: its definition, then each dependency's after a
    separator line and ``MSG: pkg/Type``.

    Args:
        name: ``pkg/Type``, a key of :data:`DEFINITIONS`.

    Returns:
        The concatenated ``.msg`` text.
    """
    parts = [DEFINITIONS[name].rstrip("\n")]
    for dep in dependencies(name):
        parts.append(f"{SEPARATOR}\nMSG: {dep}\n{DEFINITIONS[dep].rstrip(chr(10))}")
    return "\n".join(parts) + "\n"


def schema_name(name: str) -> str:
    """The ROS 2 schema name of ``pkg/Type``: ``pkg/msg/Type``."""
    package, _, type_name = name.partition("/")
    return f"{package}/msg/{type_name}"
