"""The MCAP export (``plan --mcap``, ``ptinto-opt export``), read back with mcap's reader and
the ROS 2 decoder of mcap-ros2-support (not the writer's code path), against the CSV as the
csv module reads it."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
import xml.etree.ElementTree as ET
from collections import defaultdict
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("mcap_ros2")
from mcap.reader import make_reader  # noqa: E402
from mcap_ros2.decoder import DecoderFactory  # noqa: E402

from ptinto_opt.cli import main  # noqa: E402
from ptinto_opt.robot.urdf import URDF_PATH  # noqa: E402
from ptinto_opt.ros.ros2_msgs import SEPARATOR, dependencies, schema_text  # noqa: E402
from ptinto_opt.terrain.ground import load_terrain  # noqa: E402

LEGS = range(1, 7)
ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory) -> Path:
    """The paper's plan, planned once with ``plan --mcap``."""
    out = tmp_path_factory.mktemp("mcap") / "paper"
    assert main(["plan", "--terrain", "paper", "--out", str(out), "--quiet", "--mcap"]) == 0
    return out


@pytest.fixture(scope="module")
def rows(run_dir) -> list[dict]:
    with open(run_dir / "trajectory.csv", newline="") as fh:
        return [{k: float(v) for k, v in r.items() if k != "section"}
                for r in csv.DictReader(fh)]


@pytest.fixture(scope="module")
def bag(run_dir) -> dict:
    """Every message of trajectory.mcap by topic (file order), the file order of topics,
    the schemas and channels, the metadata."""
    topics, order = defaultdict(list), []
    with open(run_dir / "trajectory.mcap", "rb") as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        header = reader.get_header()
        for _, channel, message, decoded in reader.iter_decoded_messages(
                log_time_order=False):
            topics[channel.topic].append((message.log_time, decoded))
            order.append(channel.topic)
            assert channel.message_encoding == "cdr"
        summary = reader.get_summary()
        metadata = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
    schemas = {c.topic: summary.schemas[c.schema_id].name
               for c in summary.channels.values()}
    return {"topics": topics, "order": order, "schemas": schemas, "metadata": metadata,
            "profile": header.profile}


def _urdf_joints(kind: str) -> list[ET.Element]:
    return [j for j in ET.parse(URDF_PATH).getroot().findall("joint") if j.get("type") == kind]


def _quat_close(q, expected, tol: float) -> bool:
    q, e = np.asarray(q, float), np.asarray(expected, float)
    e = e / np.linalg.norm(e)
    return min(np.abs(q - e).max(), np.abs(q + e).max()) < tol


def test_topics_their_types_and_counts(bag, rows):
    n = len(rows)
    counts = {t: len(m) for t, m in bag["topics"].items()}
    assert counts == {"/robot_description": 1, "/tf_static": 1, "/terrain": 1,
                      "/footholds": 1, "/plan/path": 1, "/joint_trajectory": 1,
                      "/joint_states": n, "/tf": n, "/foot_forces": 6 * n}
    assert bag["order"][0] == "/robot_description"
    assert bag["profile"] == "ros2"
    assert bag["schemas"]["/joint_states"] == "sensor_msgs/msg/JointState"
    assert bag["schemas"]["/tf"] == bag["schemas"]["/tf_static"] == "tf2_msgs/msg/TFMessage"
    assert bag["schemas"]["/terrain"] == "visualization_msgs/msg/MarkerArray"
    assert bag["schemas"]["/plan/path"] == "nav_msgs/msg/Path"
    assert bag["schemas"]["/joint_trajectory"] == "trajectory_msgs/msg/JointTrajectory"
    assert bag["schemas"]["/foot_forces"] == "geometry_msgs/msg/WrenchStamped"


def test_joint_states_are_the_csv_angles_in_rad_stamped_from_t_s(bag, rows):
    names = [j.get("name") for j in _urdf_joints("revolute")]
    assert len(names) == 18
    states = bag["topics"]["/joint_states"]
    for row, (log_time, msg) in zip(rows, states, strict=True):
        assert list(msg.name) == names
        got = dict(zip(msg.name, msg.position, strict=True))
        for k in (1, 2, 3):
            for j in LEGS:
                assert abs(got[f"a{k}_{j}"] - np.radians(row[f"a{k}_{j}_deg"])) < 1e-9
        ns = round(row["t_s"] * 1e9)
        assert msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec == ns == log_time
    assert states[-1][0] > states[0][0]


def test_tf_is_the_body_pose_in_the_world(bag, rows):
    joints = ET.parse(URDF_PATH).getroot().findall("joint")
    base = sorted({j.find("parent").get("link") for j in joints}
                  - {j.find("child").get("link") for j in joints})
    assert base == ["body"]
    for row, (_, msg) in zip(rows, bag["topics"]["/tf"], strict=True):
        first = msg.transforms[0]
        assert (first.header.frame_id, first.child_frame_id) == ("world", "body")
        t, r = first.transform.translation, first.transform.rotation
        assert np.abs(np.array([t.x, t.y, t.z]) - [row["body_x_m"], row["body_y_m"],
                                                   row["body_z_m"]]).max() < 1e-9
        assert _quat_close([r.x, r.y, r.z, r.w], [row["body_qx"], row["body_qy"],
                                                  row["body_qz"], row["body_qw"]], 1e-9)


def _pose(tf) -> tuple[np.ndarray, np.ndarray]:
    t, q = tf.transform.translation, tf.transform.rotation
    x, y, z, w = q.x, q.y, q.z, q.w
    rot = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                    [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                    [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
    return np.array([t.x, t.y, t.z]), rot


def _world_frames(static, dynamic) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Every frame's pose in ``world`` from the transforms of /tf_static and one /tf."""
    edges = {tf.child_frame_id: (tf.header.frame_id, *_pose(tf))
             for tf in list(static.transforms) + list(dynamic.transforms)}
    found = {"world": (np.zeros(3), np.eye(3))}

    def pose(frame: str):
        if frame not in found:
            parent, p, r = edges[frame]
            pp, pr = pose(parent)
            found[frame] = (pp + pr @ p, pr @ r)
        return found[frame]

    for frame in edges:
        pose(frame)
    return found


def test_tf_tree_puts_every_foot_on_the_csv_foot(bag, rows):
    static = bag["topics"]["/tf_static"][0][1]
    assert {tf.child_frame_id for tf in static.transforms} == {
        j.find("child").get("link") for j in _urdf_joints("fixed")}
    for i in range(0, len(rows), 7):
        frames = _world_frames(static, bag["topics"]["/tf"][i][1])
        for j in LEGS:
            expected = [rows[i][f"foot_{j}_{c}_m"] for c in "xyz"]
            assert np.abs(frames[f"foot_{j}"][0] - expected).max() < 1e-7


def test_foot_forces_are_the_csv_forces_in_each_foot_frame(bag, rows):
    static = bag["topics"]["/tf_static"][0][1]
    wrenches = bag["topics"]["/foot_forces"]
    for i in range(0, len(rows), 5):
        frames = _world_frames(static, bag["topics"]["/tf"][i][1])
        for j in LEGS:
            log_time, w = wrenches[6 * i + j - 1]
            assert w.header.frame_id == f"foot_{j}" and log_time == round(rows[i]["t_s"] * 1e9)
            f = w.wrench.force
            world = frames[f"foot_{j}"][1] @ [f.x, f.y, f.z]
            expected = [rows[i][f"f{c}_{j}_N"] for c in "xyz"]
            assert np.abs(world - expected).max() < 1e-5
            assert (w.wrench.torque.x, w.wrench.torque.y, w.wrench.torque.z) == (0, 0, 0)
    assert max(abs(w.wrench.force.z) for _, w in wrenches) > 100  # the robot's weight


def test_the_urdf_loads_in_pinocchio_with_18_joints(bag):
    pin = pytest.importorskip("pinocchio")
    text = bag["topics"]["/robot_description"][0][1].data
    assert text == URDF_PATH.read_text(encoding="utf-8")
    model = pin.buildModelFromXML(text)
    assert model.nq == 18
    assert list(model.names)[1:] == [j.get("name") for j in _urdf_joints("revolute")]


def test_the_terrain_is_one_cube_per_block(bag):
    terrain = load_terrain("paper")
    markers = bag["topics"]["/terrain"][0][1].markers
    assert len(markers) == terrain.heights_cm.size == 140
    tops = {}
    for m in markers:
        assert m.type == 1 and m.header.frame_id == "world" and m.action == 0
        i, j = int(m.pose.position.x // 0.5), int(m.pose.position.y // 0.5)
        tops[i, j] = m.pose.position.z + m.scale.z / 2
    assert len(tops) == 140
    for (i, j), top in tops.items():
        assert top == pytest.approx(terrain.heights[i, j], abs=1e-12)


def test_footholds_are_supported_feet_of_their_pace(bag, rows):
    markers = bag["topics"]["/footholds"][0][1].markers
    assert [m.id for m in markers] == sorted({int(r["pace"]) for r in rows})
    for m in markers:
        feet = np.array([[r[f"foot_{j}_{c}_m"] for c in "xyz"] for r in rows
                         if r["pace"] == m.id for j in LEGS if r[f"supp_{j}"] == 1])
        assert len(m.points) >= 6
        for p in m.points:
            d = np.abs(feet - [p.x, p.y, p.z - m.scale.z / 2]).max(axis=1)
            assert d.min() < 1e-4


def test_path_and_joint_trajectory_hold_every_row(bag, rows):
    path = bag["topics"]["/plan/path"][0][1]
    assert path.header.frame_id == "world" and len(path.poses) == len(rows)
    for row, pose in zip(rows, path.poses, strict=True):
        p = pose.pose.position
        assert abs(p.x - row["body_x_m"]) < 1e-9 and abs(p.z - row["body_z_m"]) < 1e-9
    traj = bag["topics"]["/joint_trajectory"][0][1]
    assert len(traj.points) == len(rows) and len(traj.joint_names) == 18
    for row, point in zip(rows, traj.points, strict=True):
        k = traj.joint_names.index("a2_4")
        assert abs(point.positions[k] - np.radians(row["a2_4_deg"])) < 1e-9
        t = point.time_from_start.sec + point.time_from_start.nanosec * 1e-9
        assert t == pytest.approx(row["t_s"] - rows[0]["t_s"], abs=1e-9)


def test_the_summary_is_metadata(bag, run_dir):
    summary = json.loads((run_dir / "summary.json").read_text())
    meta = bag["metadata"]["summary.json"]
    assert set(meta) == set(summary)
    for key, value in summary.items():
        assert (meta[key] if isinstance(value, str) else json.loads(meta[key])) == value


def test_export_writes_the_same_messages(run_dir, bag, tmp_path, capsys):
    out = tmp_path / "again.mcap"
    assert main(["export", str(run_dir / "trajectory.csv"), "--terrain", "paper",
                 "--out", str(out)]) == 0
    assert str(out) in capsys.readouterr().out
    with open(out, "rb") as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        states = [d for _, c, _, d in reader.iter_decoded_messages(topics=["/joint_states"])]
    assert [list(s.position) for s in states] == [
        list(d.position) for _, d in bag["topics"]["/joint_states"]]


def _one_error_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("ptinto-opt: error:"), err
    return lines[0]


def test_a_csv_that_is_not_a_trajectory_is_one_error_and_nothing_written(tmp_path, capsys):
    bad = tmp_path / "terrain.csv"
    bad.write_text("0,0,0\n0,5,0\n")
    out = tmp_path / "out" / "plan.mcap"
    assert main(["export", str(bad), "--terrain", "paper", "--out", str(out)]) == 2
    assert "header does not follow" in _one_error_line(capsys.readouterr().err)
    assert not out.parent.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["terrain.csv"]


BLOCKED = ("import sys; sys.modules['mcap'] = sys.modules['mcap_ros2'] = None; "
           "from ptinto_opt.cli import main; sys.exit(main(sys.argv[1:]))")


@pytest.mark.parametrize("command", ["export", "plan"])
def test_without_the_ros_extra_it_says_how_to_install_it(run_dir, tmp_path, command):
    out = tmp_path / ("x.mcap" if command == "export" else "run")
    args = (["export", str(run_dir / "trajectory.csv"), "--terrain", "paper"]
            if command == "export" else ["plan", "--terrain", "paper", "--mcap", "--quiet"])
    proc = subprocess.run([sys.executable, "-c", BLOCKED, *args, "--out", str(out)],
                          capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert proc.returncode == 2
    assert "pip install 'ptinto-opt[ros]'" in _one_error_line(proc.stderr)
    assert not out.exists() and proc.stdout == ""


def test_the_main_install_does_not_import_mcap():
    code = ("import sys, ptinto_opt, ptinto_opt.cli.main, ptinto_opt.ros.mcap; "
            "print(sorted(m for m in sys.modules if m.split('.')[0] in ('mcap', "
            "'mcap_ros2')))")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120, cwd=ROOT, check=True)
    assert proc.stdout.strip() == "[]"


def test_schemas_carry_their_dependencies_once_each():
    deps = dependencies("visualization_msgs/MarkerArray")
    assert deps[:2] == ["visualization_msgs/Marker", "std_msgs/Header"]
    assert len(deps) == len(set(deps))
    assert {"geometry_msgs/Point", "geometry_msgs/Quaternion", "builtin_interfaces/Duration",
            "sensor_msgs/CompressedImage", "visualization_msgs/MeshFile",
            "visualization_msgs/UVCoordinate", "std_msgs/ColorRGBA"} <= set(deps)
    text = schema_text("geometry_msgs/PoseStamped")
    assert text.split(f"{SEPARATOR}\n")[0] == "std_msgs/Header header\nPose pose\n"
    assert [part.split("\n")[0] for part in text.split(f"{SEPARATOR}\n")[1:]] == [
        "MSG: std_msgs/Header", "MSG: builtin_interfaces/Time", "MSG: geometry_msgs/Pose",
        "MSG: geometry_msgs/Point", "MSG: geometry_msgs/Quaternion"]


def test_a_run_directory_with_its_mcap_may_be_planned_again(run_dir):
    from ptinto_opt.fileio import check_output_dir
    from ptinto_opt.runs.export import RUN_FILES

    assert (run_dir / "trajectory.mcap").is_file()
    check_output_dir(run_dir, RUN_FILES)  # raises where --out could not be replaced


@pytest.mark.slow
def test_compare_writes_an_mcap_beside_each_run(tmp_path):
    out = tmp_path / "cmp"
    assert main(["compare", "--terrain", "paper", "--paces", "1", "--out", str(out),
                 "--quiet", "--mcap"]) == 0
    for method in ("optimised", "baseline", "baseline_lift25"):
        with open(out / method / "trajectory.csv") as fh:
            n = sum(1 for _ in fh) - 1
        with open(out / method / "trajectory.mcap", "rb") as fh:
            reader = make_reader(fh, decoder_factories=[DecoderFactory()])
            stats = reader.get_summary().statistics.channel_message_counts
            channels = {c.id: c.topic for c in reader.get_summary().channels.values()}
            meta = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
        counts = {channels[k]: v for k, v in stats.items()}
        assert counts["/joint_states"] == counts["/tf"] == n > 1
        assert meta["summary.json"]["method"] == method


def test_rosbags_with_ros2_jazzy_types_reads_the_same_bytes(run_dir, rows):
    """Another implementation with the ROS 2 packages' own definitions: each message
    decodes and encodes back to its bytes (the definitions and the encoding agree)."""
    typesys = pytest.importorskip("rosbags.typesys")
    store = typesys.get_typestore(typesys.Stores.ROS2_JAZZY)
    seen: dict[str, int] = defaultdict(int)
    with open(run_dir / "trajectory.mcap", "rb") as fh:
        for schema, channel, message in make_reader(fh).iter_messages():
            seen[channel.topic] += 1
            if seen[channel.topic] > 12:  # every topic, a dozen messages each
                continue
            decoded = store.deserialize_cdr(message.data, schema.name)
            assert store.serialize_cdr(decoded, schema.name) == message.data, channel.topic
            if channel.topic == "/joint_states":
                row = rows[seen[channel.topic] - 1]
                k = list(decoded.name).index("a3_6")
                assert abs(decoded.position[k] - np.radians(row["a3_6_deg"])) < 1e-9
    assert len(seen) == 9
