"""Pictures of PTinto trajectories (headless, matplotlib Agg): views of one state,
animations, comparison plots; it imports the robot, ground and trajectory modules only,
never a planner.
"""

from .animate import render_animation
from .compare import plot_comparison
from .forces import plot_forces
from .stability import stability_margins, support_hull
from .views import render_views, row_for_pace

__all__ = ["render_animation", "plot_comparison", "plot_forces", "render_views",
           "row_for_pace",
           "stability_margins", "support_hull"]
