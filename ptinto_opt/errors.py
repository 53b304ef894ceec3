"""The one exception hierarchy of ptinto-opt; the CLI turns any of them into one line."""

from __future__ import annotations


class PtintoError(Exception):
    """Base class of every error ptinto-opt raises on purpose (exit code 2 in the CLI)."""


class TerrainError(PtintoError):
    """A terrain file or specification that cannot be used (names file, row, column)."""


class StartError(PtintoError):
    """A start position the robot cannot stand on in its rest pose."""


class TrajectoryFormatError(PtintoError):
    """A trajectory CSV that does not follow PTINTO.md section 6."""


class NoSolutionFound(PtintoError):
    """An optimisation problem the solver could not solve (infeasible or failed)."""


class EvaluationError(PtintoError):
    """A function evaluation of the optimiser that failed (not a numerical outcome)."""


class MovementListError(PtintoError):
    """A movement list with an unknown command or bad arguments (names the line)."""


class GoalError(PtintoError):
    """A goal that cannot be walked to: behind the start, or beyond the coordinate limit."""


class SweepError(PtintoError):
    """A sweep that cannot start or go on: bad options, a directory holding another sweep,
    a scheduler that does not answer."""


class LoadError(PtintoError):
    """A payload or friction coefficient that is not a physical value."""


class StaticsError(PtintoError):
    """A state without static equilibrium (its centre of mass outside the support, or no
    forces within the friction pyramid): names the row, pace and section."""


class NoRoute(PtintoError):
    """No route leads from the start to the goal: names the blocking region (its extent in
    metres, block rows and columns, heights) and the rule (largest step, clearance)."""


class SurveyError(TerrainError):
    """A survey source that cannot be turned into blocks: unreadable or truncated, without
    a CRS or a height unit that can be told, empty, outside the region, beyond the limits,
    or needing the ``survey`` extra (names the file and the cause)."""
