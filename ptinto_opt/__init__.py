"""ptinto-opt: a constrained-optimisation gait planner for the PTinto hexapod.

Layout: ``geometry``, ``urdf``, ``model`` (the robot); ``ground`` (terrain); ``errors``,
``fileio``; ``trajectory``, ``run``, ``metrics`` (states, results, numbers); ``checker``
(PTINTO.md section 5); ``baseline`` (the paper's method); ``optimiser`` (the planner);
``methods`` (the compared methods); ``statics`` (PTINTO.md section 8: forces, actuator
loads, work); ``viz`` (pictures); ``show`` (the 3-D HTML page); ``movement`` (movement
lists); ``cli`` (the ``ptinto-opt`` command, the only place that prints and sets exit
codes).
The names in ``__all__`` are imported from their modules on first use.
"""

from __future__ import annotations

from .lazy import lazy_exports

__version__ = "0.1.0"

_HOMES = {
    "load_terrain": "ground",
    "Terrain": "ground",
    "plan": "optimiser",
    "prepare": "optimiser",
    "PlannerParams": "optimiser",
    "Formulation": "optimiser",
    "Limits": "optimiser",
    "Search": "optimiser",
    "SolverParams": "optimiser",
    "walk_stepwise": "baseline",
    "check_trajectory": "checker",
    "Trajectory": "trajectory",
    "read_csv": "trajectory",
    "RunResult": "run",
    "certify_and_export": "run",
    "run_method": "methods",
    "COMPARED": "methods",
    "parse_movement_list": "movement",
    "run_movement_list": "movement",
    "PtintoError": "errors",
    "compute_statics": "statics.stream",
    "Statics": "statics.stream",
    "Loads": "statics.loads",
}

__all__ = list(_HOMES)
__getattr__, __dir__ = lazy_exports(__name__, _HOMES)
