"""Movement lists: a queue of movements run as one trajectory (``docs/movement-lists.md``).

:mod:`.parse` turns the text into checked :class:`Command` records; :mod:`.run` runs them
with either planner. The ``ptinto-opt run`` command is in :mod:`ptinto_opt.cli.run`.
"""

from ptinto_opt.movement.parse import (
    USAGE,
    Angles,
    Baseline,
    Command,
    Height,
    Lower,
    PlanTo,
    Progress,
    Raise,
    Rotate,
    Turn,
    Walk,
    WalkTo,
    check_sequence,
    parse_movement_list,
)
from ptinto_opt.movement.runner import MAX_YAW, knot_from_state, run_movement_list

__all__ = ["MAX_YAW", "USAGE", "Angles", "Baseline", "Command", "Height", "Lower", "PlanTo",
           "Progress", "Raise", "Rotate", "Turn", "Walk", "WalkTo", "check_sequence",
           "knot_from_state", "parse_movement_list", "run_movement_list"]
