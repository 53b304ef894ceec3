"""The optimiser: CasADi pace problems on the loaded model, their solvers, the pace planner
(docs/optimiser.md). The names in ``__all__`` are imported on first use, so the light
modules (``params``, ``densify``) load without CasADi."""

from __future__ import annotations

from ptinto_opt.lazy import lazy_exports

_HOMES = {
    "Knot": "densify",
    "PlannerParams": "params",
    "Formulation": "params",
    "Limits": "params",
    "PaceParams": "params",
    "Search": "params",
    "Routing": "params",
    "Expansion": "expansions",
    "SolverParams": "params",
    "PacePlanner": "pace",
    "plan": "planner",
    "prepare": "planner",
}

__all__ = list(_HOMES)
__getattr__, __dir__ = lazy_exports(__name__, _HOMES)
