"""Meshcat scenes recorded without a server, and their animation.

:class:`CommandRecorder` stands in for meshcat's server connection (its ``ViewerWindow``):
a ``meshcat.Visualizer`` built on it keeps each command's msgpack bytes, in order, instead
of sending them, so no server process or socket is ever opened; the page replays the bytes
with meshcat's own viewer. :class:`Animation` is meshcat's ``set_animation`` command with
every track in three.js's own JSON form (``times`` and ``values`` arrays, here float32
typed arrays, which meshcat's decoder reads natively): its keys are trajectory rows and its
clips run at :data:`ptinto_opt.robot.trajectory.STEPS_PER_SECOND`, so its time is ``t_s``.
"""

from __future__ import annotations

from dataclasses import dataclass

import meshcat
import numpy as np
import umsgpack

from ptinto_opt.robot.trajectory import STEPS_PER_SECOND

ROOT = "ptinto"  # every node of the scene is under /meshcat/ptinto
FLOAT32_ARRAY = 0x17  # msgpack extension code of a Float32Array (meshcat, msgpack-lite)


class CommandRecorder:
    """What meshcat's ``Visualizer`` needs of a window: ``send``. Keeps the commands."""

    def __init__(self) -> None:
        self.commands: list[bytes] = []

    def send(self, command) -> None:
        """Record ``command`` (a meshcat command, or its lowered dict) as meshcat's server
        would get it."""
        self.commands.append(umsgpack.packb(command if isinstance(command, dict)
                                            else command.lower()))


def recording_visualizer() -> tuple[meshcat.Visualizer, CommandRecorder]:
    """A meshcat visualizer that records (no server), and its recorder."""
    recorder = CommandRecorder()
    return meshcat.Visualizer(window=recorder), recorder


@dataclass
class Track:
    """Keys of one property of one node: ``rows`` (k,), ``values`` (k, m) floats or (k,)
    booleans (``jstype`` "boolean": three.js steps between them)."""

    jstype: str
    rows: np.ndarray
    values: np.ndarray

    def thinned(self, last_row: int) -> Track:
        """Without the keys that change nothing (equal to both neighbours; for booleans,
        equal to the one before), and ending at ``last_row``."""
        rows, values = np.asarray(self.rows, dtype=int), np.asarray(self.values)
        if self.jstype == "boolean":
            keep = np.concatenate([[True], values[1:] != values[:-1]])
        else:
            v = values.astype(np.float32).reshape(len(values), -1)
            same = np.all(v[1:] == v[:-1], axis=1)
            keep = np.concatenate([[True], ~(same[:-1] & same[1:]), [True]])[:len(v)]
        rows, values = rows[keep], values[keep]
        if rows[-1] < last_row:
            rows, values = np.append(rows, last_row), np.concatenate([values, values[-1:]])
        return Track(self.jstype, rows, values)

    def lower(self, name: str) -> dict:
        if self.jstype == "boolean":
            values = [bool(v) for v in self.values]
        else:
            values = umsgpack.Ext(FLOAT32_ARRAY, np.asarray(self.values, np.float32).tobytes())
        return {"name": "." + name, "type": self.jstype,
                "times": umsgpack.Ext(FLOAT32_ARRAY, self.rows.astype(np.float32).tobytes()),
                "values": values}


class Animation:
    """Tracks by meshcat path and property name (position, quaternion [x, y, z, w],
    scale, visible)."""

    def __init__(self, vis: meshcat.Visualizer, fps: float = STEPS_PER_SECOND):
        self.vis = vis
        self.fps = fps
        self.tracks: dict[str, dict[str, Track]] = {}

    def path(self, node: str) -> str:
        """The meshcat path of ``node`` (relative to the visualizer's root)."""
        return self.vis[node].path.lower()

    def set(self, node: str, prop: str, jstype: str, rows, values) -> None:
        """Key ``prop`` of ``node`` at ``rows`` to ``values`` (one per row)."""
        rows = np.asarray(rows, dtype=int)
        values = np.asarray(values, dtype=bool if jstype == "boolean" else float)
        if len(rows) == 0 or len(rows) != len(values) or np.any(np.diff(rows) <= 0):
            raise ValueError(f"{node}.{prop}: keys must be one per row, rows increasing")
        self.tracks.setdefault(self.path(node), {})[prop] = Track(jstype, rows, values)

    def command(self, last_row: int) -> dict:
        """meshcat's ``set_animation`` command, paused at the start; every track thinned
        and ended at ``last_row``, so that every clip lasts the whole run."""
        animations = [{"path": path, "clip": {
            "fps": self.fps, "name": "default",
            "tracks": [t.thinned(last_row).lower(name) for name, t in props.items()]}}
            for path, props in self.tracks.items()]
        return {"type": "set_animation", "animations": animations,
                "options": {"play": False, "repetitions": 1}, "path": ""}
