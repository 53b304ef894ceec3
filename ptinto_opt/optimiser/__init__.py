"""The optimiser: CasADi pace problems on the loaded model, their solvers, the pace planner
(docs/optimiser.md). The names in ``__all__`` are imported on first use, so the light
modules (``params``, ``densify``) load without CasADi."""

from __future__ import annotations

import importlib

_HOMES = {
    "Knot": "densify",
    "PlannerParams": "params",
    "PacePlanner": "pace",
    "plan": "planner",
    "prepare": "planner",
}

__all__ = list(_HOMES)


def __getattr__(name: str):
    if name not in _HOMES:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{_HOMES[name]}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted([*globals(), *__all__])
