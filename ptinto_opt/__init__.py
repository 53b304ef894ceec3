"""ptinto-opt: a constrained-optimisation gait planner for the PTinto hexapod.

The packages, lowest first (each imports only from those before it; docs/architecture.md):
``robot`` (geometry, frames, URDF model, trajectories), ``terrain`` (the block grid, its
families and passability bounds), ``statics`` (forces, loads, work, the stability margin),
``verify`` (the invariant checker, leg solids, the mirror witness), ``navigation`` (goals,
routes), ``runs`` (a run's result, metrics, certification and export), ``planners`` (the
paper's stepwise baseline, the optimiser, the compared methods), ``movement`` (movement
lists), ``viz`` and ``show`` (pictures, the 3-D page), ``sweep`` (many runs), ``cli`` (the
``ptinto-opt`` command, the only place that prints and sets exit codes). The plain modules
beside them (``errors``, ``input_limits``, ``fileio``, ``jsonio``, ``interrupts``,
``notices``, ``lazy``) serve all.
The names in ``__all__`` are imported from their modules on first use.
"""

from __future__ import annotations

from ptinto_opt.lazy import lazy_exports

__version__ = "0.1.0"

_HOMES = {
    "load_terrain": "terrain.ground",
    "Terrain": "terrain.ground",
    "plan": "planners.optimiser",
    "prepare": "planners.optimiser",
    "PlannerParams": "planners.optimiser",
    "Formulation": "planners.optimiser",
    "Limits": "planners.optimiser",
    "PaceParams": "planners.optimiser",
    "Search": "planners.optimiser",
    "Routing": "planners.optimiser",
    "Expansion": "planners.optimiser",
    "SolverParams": "planners.optimiser",
    "walk_stepwise": "planners.baseline",
    "check_trajectory": "verify.checker",
    "Trajectory": "robot.trajectory",
    "read_csv": "robot.trajectory",
    "RunResult": "runs.result",
    "certify_and_export": "runs.export",
    "run_method": "planners.methods",
    "COMPARED": "planners.methods",
    "parse_movement_list": "movement",
    "run_movement_list": "movement",
    "PtintoError": "errors",
    "compute_statics": "statics.stream",
    "Statics": "statics.stream",
    "Loads": "statics.loads",
}

__all__ = list(_HOMES)
__getattr__, __dir__ = lazy_exports(__name__, _HOMES)
