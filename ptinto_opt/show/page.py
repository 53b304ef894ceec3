"""The self-contained HTML page of a recorded scene: meshcat's bundled viewer (three.js)
inlined, the scene's commands as data, and plain HTML controls (assets/page.js): play and
pause, speed, a time slider with the pace and section, camera presets. It fetches nothing:
it works opened from disk, offline, with no server.
"""

from __future__ import annotations

import base64
import html
import json
from pathlib import Path

import meshcat

from ptinto_opt.fileio import atomic_path
from ptinto_opt.show.marks import FORCE_COLOUR, FORCE_SCALE
from ptinto_opt.show.render import Scene
from ptinto_opt.viz.draw import COLORS

ASSETS = Path(__file__).resolve().parent / "assets"
VIEWER_JS = Path(meshcat.__file__).resolve().parent / "viewer" / "dist" / "main.min.js"
SPEEDS = (0.25, 0.5, 1, 2, 4, 8, 16, 32)
DEFAULT_SPEED = 4
FOV = 40  # [deg] vertical field of view of the camera
VIEWS = {  # camera offset from the body centre [m], world frame; the paper's three views
    "3d": (-5.0, -5.6, 3.4),
    "front": (-8.0, 0.0, 0.4),  # looking along +x, +y to the left
    "side": (0.0, -8.0, 0.4),  # looking along +y, +x to the right
    "top": (0.0, -0.001, 8.5),  # looking down, +x to the right
}
VIEW_NAMES = {"3d": "3-D", "front": "front", "side": "side", "top": "top"}


def _legend(forces: bool) -> list[tuple[str, str]]:
    items = [("body", COLORS["body_fill"]), ("femur", COLORS["femur"]),
             ("tibia", COLORS["tibia"]), ("hip actuator", COLORS["hip"]),
             ("knee actuator", COLORS["knee"]), ("supported foot \u00d7", COLORS["cross"]),
             ("support polygon", COLORS["support"]), ("centre of mass", COLORS["com"])]
    force = (f"foot force ({FORCE_SCALE * 1000:g} m per kN)", FORCE_COLOUR)
    return items + ([force] if forces else [])


def page_html(scene: Scene, title: str) -> str:
    """The page's text."""
    data = {
        "commands": [base64.b64encode(c).decode("ascii") for c in scene.commands],
        "sections": scene.sections,
        "n_rows": scene.n_rows,
        "last_row": int(scene.rows[-1]),
        "fps": scene.fps,
        "body_node": scene.body_node,
        "views": VIEWS,
        "fov": FOV,
    }
    # In a <script> element only "</" could end it early: JSON may write it as "<\/".
    payload = json.dumps(data, separators=(",", ":")).replace("</", "<\\/")
    speeds = "".join(f'<option value="{s}"{" selected" if s == DEFAULT_SPEED else ""}>'
                     f"{s}\u00d7</option>" for s in SPEEDS)
    views = "".join(f'<button type="button" data-view="{k}">{v}</button>'
                    for k, v in VIEW_NAMES.items())
    legend = "".join(f'<span style="--swatch: {c}">{html.escape(t)}</span>'
                     for t, c in _legend(scene.forces))
    return f"""<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>{html.escape(title)}</title>
<style>
{(ASSETS / "page.css").read_text(encoding="utf-8")}</style>
</head>
<body>
<div id="meshcat-pane"></div>
<div id="ptinto-title">{html.escape(title)}</div>
<div id="ptinto-bar">
<button type="button" id="ptinto-play">play</button>
<label>speed <select id="ptinto-speed">{speeds}</select></label>
<input type="range" id="ptinto-time" min="0" max="1" step="0.1" value="0"
 aria-label="time [s]">
<span id="ptinto-label"></span>
<span>camera {views}</span>
<label><input type="checkbox" id="ptinto-follow" checked> follow</label>
<div id="ptinto-legend">{legend}</div>
</div>
<script>
{VIEWER_JS.read_text(encoding="utf-8")}
</script>
<script type="application/json" id="ptinto-data">{payload}</script>
<script>
{(ASSETS / "page.js").read_text(encoding="utf-8")}</script>
</body>
</html>
"""


def write_page(scene: Scene, out: str | Path, title: str) -> Path:
    """Write the page to ``out`` atomically; returns ``out``."""
    out = Path(out)
    text = page_html(scene, title)
    with atomic_path(out) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return out
