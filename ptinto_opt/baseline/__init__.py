"""The paper's stepwise method (PTINTO.md section 4): the baseline planner."""

from .stepwise import DEFAULT_MAX_PACES, DEG_STEP, STEP, walk_stepwise

__all__ = ["DEFAULT_MAX_PACES", "DEG_STEP", "STEP", "walk_stepwise"]
