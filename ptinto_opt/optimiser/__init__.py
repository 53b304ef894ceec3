"""The optimiser: CasADi kinematics of the loaded model, section problems, pace planner."""

from .densify import Knot
from .params import PlannerParams
from .planner import PacePlanner, plan, prepare

__all__ = ["Knot", "PacePlanner", "PlannerParams", "plan", "prepare"]
