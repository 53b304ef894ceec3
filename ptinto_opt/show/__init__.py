"""``ptinto-opt show``: a run replayed in 3-D in one self-contained HTML page (meshcat's
viewer, the robot from ``models/ptinto.urdf`` through Pinocchio's MeshcatVisualizer),
recorded without a server. docs/show.md tells the story.
"""

import warnings

with warnings.catch_warnings():  # meshcat imports its server, which show never starts,
    warnings.simplefilter("ignore", DeprecationWarning)  # and that a deprecated pyzmq part
    import meshcat  # noqa: F401

from ptinto_opt.show.page import page_html, write_page  # noqa: E402
from ptinto_opt.show.reader import read_show_csv  # noqa: E402
from ptinto_opt.show.render import MAX_FRAMES, Scene, build_scene, check_on_terrain  # noqa: E402

__all__ = ["MAX_FRAMES", "Scene", "build_scene", "check_on_terrain", "page_html",
           "read_show_csv", "write_page"]
