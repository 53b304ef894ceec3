"""Pictures of PTinto trajectories (headless, matplotlib Agg).

- :mod:`.scene`: the robot's world points at chosen rows (body prism, leg points, CoM).
- :mod:`.stability`: support polygon; the stability margin (the checker's).
- :mod:`.draw`: drawing primitives (robot artists, terrain), colours.
- :mod:`.views`: :func:`render_views`, four views of one state.
- :mod:`.animate`: :func:`render_animation`, a GIF/MP4 of a trajectory.
- :mod:`.compare`: :func:`plot_comparison`, figures comparing several runs.
- :mod:`.output`: atomic file writing.

Imports the robot, ground and trajectory modules only, never a planner.
"""

from .animate import render_animation
from .compare import plot_comparison
from .stability import stability_margins, support_hull
from .views import render_views, row_for_pace

__all__ = ["render_animation", "plot_comparison", "render_views", "row_for_pace",
           "stability_margins", "support_hull"]
