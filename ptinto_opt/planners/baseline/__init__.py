"""The paper's stepwise method (PTINTO.md section 4) and its rotation (section 7): the
baseline planner."""

from ptinto_opt.planners.baseline.rotate import RotateEnd, rotate
from ptinto_opt.planners.baseline.stepwise import DEG_STEP, STEP, Walker
from ptinto_opt.planners.baseline.walk import (
           DEFAULT_MAX_PACES,
           lower_blocked_reason,
           one_pace,
           walk_stepwise,
)

__all__ = ["DEFAULT_MAX_PACES", "DEG_STEP", "STEP", "RotateEnd", "Walker",
           "lower_blocked_reason", "one_pace", "rotate", "walk_stepwise"]
