"""The three methods every comparison runs, named once.

``optimised`` (the optimising planner), ``baseline`` (the paper's stepwise method as
published) and ``baseline_lift25`` (the stepwise method with the raise ended at 25 cm,
PTINTO.md section 4). The CLI's ``compare`` and the benchmark scripts run them from here.
"""

from __future__ import annotations

from .baseline import walk_stepwise
from .ground import Terrain
from .run import RunResult

_LIFT = {"baseline": None, "baseline_lift25": 0.25}  # [m]
BASELINES = tuple(_LIFT)  # the paper's method, literal and with lift 25 cm
COMPARED = ("optimised", *BASELINES)


def run_method(method: str, terrain: Terrain, **kwargs) -> RunResult:
    """Plan ``terrain`` with one of :data:`COMPARED`; ``kwargs`` go to the planner
    (``start_xy``, ``goal_x``, ``max_paces``)."""
    if method == "optimised":
        from .optimiser import plan  # deferred: casadi

        return plan(terrain, **kwargs)
    return walk_stepwise(terrain, lift=_LIFT[method], **kwargs)
