"""Pictures of PTinto trajectories (headless, matplotlib Agg): views of one state,
animations, comparison plots; it imports the robot, ground and trajectory modules only,
never a planner.
"""

from ptinto_opt.viz.animate import render_animation
from ptinto_opt.viz.compare import plot_comparison
from ptinto_opt.viz.forces import plot_forces
from ptinto_opt.viz.stability import stability_margins, support_hull
from ptinto_opt.viz.views import render_views, row_for_pace

__all__ = ["render_animation", "plot_comparison", "plot_forces", "render_views",
           "row_for_pace",
           "stability_margins", "support_hull"]
