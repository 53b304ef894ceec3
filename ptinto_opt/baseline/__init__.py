"""The paper's stepwise method (PTINTO.md section 4) and its rotation (section 7): the
baseline planner."""

from .rotate import RotateEnd, rotate
from .stepwise import DEG_STEP, STEP, Walker
from .walk import DEFAULT_MAX_PACES, lower_blocked_reason, one_pace, walk_stepwise

__all__ = ["DEFAULT_MAX_PACES", "DEG_STEP", "STEP", "RotateEnd", "Walker",
           "lower_blocked_reason", "one_pace", "rotate", "walk_stepwise"]
