"""A trajectory CSV (PTINTO.md section 6, with section 8's columns where it has them) as one
MCAP file of ROS 2 messages (CDR), for a robot stack or Foxglove (docs/foxglove.md).

Topics, in the order they are written: ``/robot_description`` (std_msgs/String, the URDF),
``/tf_static`` (the URDF's fixed joints), ``/terrain`` (a cube per block), ``/footholds``
(the supported feet of each pace), ``/plan/path`` (the body poses), ``/joint_trajectory``
(every row a point), all stamped at the first row; then per row ``/joint_states`` (the 18
angles [rad]), ``/tf`` (world -> the URDF's root link, and the movable joints) and, with
section 8's columns, ``/foot_forces`` (geometry_msgs/WrenchStamped, one per foot, in the
foot's frame). The summary.json beside the CSV becomes the metadata record
``summary.json``. Written with ``mcap-ros2-support`` (``pip install 'ptinto-opt[ros]'``),
imported only here and only when a file is written; the file appears whole or not at all.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from importlib.metadata import version
from pathlib import Path

import numpy as np

from ptinto_opt.errors import PtintoError, TrajectoryFormatError
from ptinto_opt.fileio import atomic_path, read_text_file
from ptinto_opt.robot.geometry import LEG_NAMES, PTINTO
from ptinto_opt.robot.trajectory import Trajectory, parse_csv_text
from ptinto_opt.robot.urdf import URDF_PATH, build_urdf
from ptinto_opt.ros import messages as msg
from ptinto_opt.ros.ros2_msgs import schema_name, schema_text
from ptinto_opt.ros.urdftree import parse_joints
from ptinto_opt.terrain.ground import Terrain

INSTALL_HINT = ("writing MCAP needs the optional packages mcap and mcap-ros2-support: "
                "pip install 'ptinto-opt[ros]'")
SUMMARY_METADATA = "summary.json"  # the metadata record holding the run's summary
TOPICS = {  # topic: message type (pkg/Type)
    "/robot_description": "std_msgs/String",
    "/tf_static": "tf2_msgs/TFMessage",
    "/terrain": "visualization_msgs/MarkerArray",
    "/footholds": "visualization_msgs/MarkerArray",
    "/plan/path": "nav_msgs/Path",
    "/joint_trajectory": "trajectory_msgs/JointTrajectory",
    "/joint_states": "sensor_msgs/JointState",
    "/tf": "tf2_msgs/TFMessage",
    "/foot_forces": "geometry_msgs/WrenchStamped",
}


@dataclass(frozen=True)
class McapReport:
    """What :func:`write_mcap` wrote.

    Attributes:
        path: the MCAP file.
        counts: messages per topic.
        footholds: footholds shown on ``/footholds``.
        metadata: names of the metadata records.
    """

    path: Path
    counts: dict
    footholds: int
    metadata: tuple[str, ...]


def require_ros() -> None:
    """Raise :class:`PtintoError` (one line: how to install them) where the optional MCAP
    packages are missing."""
    try:
        import mcap.writer  # noqa: F401
        import mcap_ros2.writer  # noqa: F401
    except ImportError:
        raise PtintoError(INSTALL_HINT) from None


def robot_description() -> str:
    """The URDF text: ``models/ptinto.urdf`` where it is there (a source checkout), else
    the same text generated from the geometry (:func:`ptinto_opt.robot.urdf.build_urdf`)."""
    return URDF_PATH.read_text(encoding="utf-8") if URDF_PATH.is_file() else build_urdf()


def read_trajectory(path: str | Path) -> tuple[Trajectory, np.ndarray]:
    """A trajectory CSV and its ``t_s`` column [s]; anything off the schema raises
    :class:`TrajectoryFormatError`."""
    text = read_text_file(path, "trajectory file", TrajectoryFormatError)
    traj = parse_csv_text(text, str(path))
    lines = [ln for ln in text.splitlines()[1:] if ln.strip()]
    return traj, np.array([float(ln.split(",", 4)[3]) for ln in lines])


def summary_beside(path: str | Path) -> dict | None:
    """The summary.json beside ``path`` (a JSON object), or None where there is none."""
    where = Path(path).parent / "summary.json"
    if not where.is_file():
        return None
    try:
        record = json.loads(where.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise PtintoError(f"{where}: not a readable summary ({exc})") from None
    if not isinstance(record, dict):
        raise PtintoError(f"{where}: not a summary (a JSON object)")
    return record


def metadata_of(record: dict) -> dict[str, str]:
    """MCAP metadata (string to string) of a summary record: a string value as it is,
    any other value as JSON."""
    return {str(k): v if isinstance(v, str) else json.dumps(v) for k, v in record.items()}


def write_mcap(trajectory_csv: str | Path, terrain: Terrain, out: str | Path,
               urdf_text: str | None = None) -> McapReport:
    """Write the MCAP file of a trajectory CSV.

    Args:
        trajectory_csv: the CSV (PTINTO.md section 6; section 8's columns optional).
        terrain: the ground it was planned on (for ``/terrain``).
        out: the MCAP file to write (atomically).
        urdf_text: the robot's URDF (default :func:`robot_description`).

    Returns:
        The file, its message counts per topic and its metadata records.
    """
    require_ros()
    from mcap_ros2.writer import Writer  # deferred: an optional extra

    traj, t_s = read_trajectory(trajectory_csv)
    record = summary_beside(trajectory_csv)
    urdf = robot_description() if urdf_text is None else urdf_text
    frames = msg.frames_of(traj, t_s, parse_joints(urdf))
    t0 = int(frames.stamps_ns[0])
    counts = dict.fromkeys(TOPICS, 0)
    meta: list[str] = []
    with atomic_path(out) as tmp, open(tmp, "wb") as fh:
        writer = Writer(fh)
        schemas = {name: writer.register_msgdef(schema_name(name), schema_text(name))
                   for name in sorted(set(TOPICS.values()))}

        def put(topic: str, message: dict, ns: int) -> None:
            writer.write_message(topic, schemas[TOPICS[topic]], message, log_time=ns,
                                 publish_time=ns, sequence=counts[topic])
            counts[topic] += 1

        put("/robot_description", {"data": urdf}, t0)
        put("/tf_static", msg.tf_static(frames), t0)
        put("/terrain", msg.terrain_markers(terrain, t0), t0)
        holds, n_holds = msg.footholds(frames, PTINTO.foot_half_width)
        put("/footholds", holds, t0)
        put("/plan/path", msg.body_path(frames), t0)
        put("/joint_trajectory", msg.joint_trajectory(frames), t0)
        wrenches = (msg.foot_wrenches(frames, tuple(f"foot_{leg}" for leg in LEG_NAMES))
                    if traj.has_statics else None)
        rows = zip(frames.stamps_ns.tolist(), msg.joint_states(frames),
                   msg.tf_messages(frames), strict=True)
        for i, (ns, state, tf) in enumerate(rows):
            put("/joint_states", state, ns)
            put("/tf", tf, ns)
            for wrench in wrenches[i] if wrenches is not None else ():
                put("/foot_forces", wrench, ns)
        writer.add_metadata("ptinto-opt", {"version": version("ptinto-opt"),
                                           "terrain": terrain.name,
                                           "trajectory": Path(trajectory_csv).name,
                                           "fixed_frame": msg.WORLD,
                                           "base_link": frames.base})
        meta.append("ptinto-opt")
        if record is not None:
            writer.add_metadata(SUMMARY_METADATA, metadata_of(record))
            meta.append(SUMMARY_METADATA)
        writer.finish()
    return McapReport(Path(out), {k: v for k, v in counts.items() if v}, n_holds,
                      tuple(meta))
