"""Draw docs/img/foxglove_paper.png from an MCAP file written by ``ptinto-opt export``: the
messages decoded by mcap's reader with the ROS 2 decoder, drawn with matplotlib (headless).
It shows what the file holds, not Foxglove's own rendering.

    ptinto-opt plan --terrain paper --out runs/paper --mcap
    python docs/img/foxglove_paper.py runs/paper/trajectory.mcap docs/img/foxglove_paper.png
"""

from __future__ import annotations

import sys
from collections import defaultdict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from mcap.reader import make_reader  # noqa: E402
from mcap_ros2.decoder import DecoderFactory  # noqa: E402

from ptinto_opt.robot.frames import rot_from_quat  # noqa: E402


def _pose(tf):
    t, q = tf.transform.translation, tf.transform.rotation
    return np.array([t.x, t.y, t.z]), rot_from_quat([q.w, q.x, q.y, q.z])


def world_points(static, dynamic) -> dict[str, np.ndarray]:
    """Every frame's origin in ``world`` from /tf_static and one /tf message."""
    edges = {tf.child_frame_id: (tf.header.frame_id, *_pose(tf))
             for tf in list(static.transforms) + list(dynamic.transforms)}
    found = {"world": (np.zeros(3), np.eye(3))}

    def pose(frame):
        if frame not in found:
            parent, p, r = edges[frame]
            pp, pr = pose(parent)
            found[frame] = (pp + pr @ p, pr @ r)
        return found[frame]

    return {f: pose(f)[0] for f in edges}


def main(src: str, out: str) -> None:
    topics = defaultdict(list)
    with open(src, "rb") as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        for _, channel, _, msg in reader.iter_decoded_messages():
            topics[channel.topic].append(msg)
    blocks = topics["/terrain"][0].markers
    holds = topics["/footholds"][0].markers
    path = np.array([[p.pose.position.x, p.pose.position.y, p.pose.position.z]
                     for p in topics["/plan/path"][0].poses])
    static, tfs = topics["/tf_static"][0], topics["/tf"]

    fig = plt.figure(figsize=(13, 6.6))
    top = fig.add_subplot(1, 2, 1)
    tops = np.array([m.pose.position.z + m.scale.z / 2 for m in blocks])
    cmap = plt.get_cmap("Greys")
    for m, h in zip(blocks, tops, strict=True):
        x, y = m.pose.position.x - m.scale.x / 2, m.pose.position.y - m.scale.y / 2
        top.add_patch(plt.Rectangle((x, y), m.scale.x, m.scale.y, ec="0.6", lw=0.4,
                                    fc=cmap(0.1 + 3.0 * h)))
    for m in holds:
        pts = np.array([[p.x, p.y] for p in m.points])
        top.scatter(pts[:, 0], pts[:, 1], s=9, marker="s", color="tab:orange", zorder=3)
    top.plot(path[:, 0], path[:, 1], color="tab:blue", lw=1.5, label="/plan/path (body)")
    top.scatter([], [], s=9, marker="s", color="tab:orange", label="/footholds")
    top.set_aspect("equal")
    top.set_xlim(-0.3, 7.3)
    top.set_ylim(-0.9, 5.9)
    top.set_xlabel("world x [m]")
    top.set_ylabel("world y [m]")
    top.set_title("/terrain (grey: block top, 0-20 cm), /footholds, /plan/path", fontsize=10)
    top.legend(loc="upper right", fontsize=8)

    ax = fig.add_subplot(1, 2, 2, projection="3d")
    i = int(np.argmin(np.abs(path[:, 0] - 3.6)))  # a state on the blocks
    cx, cy = path[i, 0], path[i, 1]
    for m in blocks:
        h = m.pose.position.z + m.scale.z / 2
        x0, y0 = m.pose.position.x - 0.25, m.pose.position.y - 0.25
        if h > 0 and abs(x0 + 0.25 - cx) < 1.5 and abs(y0 + 0.25 - cy) < 1.5:
            ax.bar3d(x0, y0, 0.0, 0.5, 0.5, h, color="0.8", alpha=0.5, shade=True, lw=0)
    pts = world_points(static, tfs[i])
    for name in ("coxa", "v2"):
        ring = np.array([pts[f"{name}_{j}"] for j in (1, 2, 3, 4, 5, 6, 1)])
        ax.plot(*ring.T, color="0.35", lw=1.5)
    for j in range(1, 7):
        ax.plot(*np.array([pts[f"coxa_{j}"], pts[f"v2_{j}"]]).T, color="0.35", lw=1.5)
        ax.plot(*np.array([pts[f"coxa_{j}"], pts[f"knee_{j}"]]).T, color="tab:blue", lw=2.5)
        ax.plot(*np.array([pts[f"knee_{j}"], pts[f"foot_{j}"]]).T, color="tab:green", lw=2.5)
        ax.scatter(*pts[f"foot_{j}"], color="k", s=12)
    near = np.abs(path[:, 0] - cx) < 1.5
    ax.plot(*path[near].T, color="tab:blue", lw=1, alpha=0.6)
    ax.set_xlim(cx - 1.5, cx + 1.5)
    ax.set_ylim(cy - 1.5, cy + 1.5)
    ax.set_zlim(0, 1.6)
    ax.set_box_aspect((3, 3, 1.6))
    ax.view_init(elev=18, azim=-58)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.set_title(f"row {i}: the robot from /tf_static + /tf (femur blue, tibia green, "
                 "feet black) on /terrain", fontsize=10)
    fig.suptitle(f"{src.rsplit('/', 1)[-1]}: the paper's plan, its ROS 2 messages decoded "
                 "(mcap + mcap-ros2-support) and drawn with matplotlib - not a Foxglove "
                 "screenshot", fontsize=11)
    fig.tight_layout(rect=(0, 0.02, 1, 0.95))
    fig.savefig(out, dpi=110)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
