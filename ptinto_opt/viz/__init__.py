"""Pictures of PTinto trajectories (headless, matplotlib Agg): views of one state,
animations, comparison plots; it imports the robot, ground and trajectory modules only,
never a planner.
"""

from .animate import render_animation
from .compare import plot_comparison
from .stability import stability_margins, support_hull
from .views import render_views, row_for_pace

__all__ = ["render_animation", "plot_comparison", "render_views", "row_for_pace",
           "stability_margins", "support_hull"]
