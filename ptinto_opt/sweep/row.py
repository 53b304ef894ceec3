"""One row of a sweep: a task run and certified in a worker (a process of the local pool or
of a Dask worker), its numbers those of ``plan``'s summary.json, as text cells.

A run that raises becomes a row with status ``error`` and the message as its reason: the
sweep goes on. Rows are strings, so a row read back from sweep.csv is the row written.
"""

from __future__ import annotations

import math
import threading
import time

from ptinto_opt.sweep.tasks import Task

COLUMNS = ("method", "family", "value", "seed", "status", "reason", "paces", "distance_m",
           "mean_stride_m", "min_stability_margin_m", "wall_time_s")
VERDICTS = ("reached", "impassable", "blocked", "paces_exhausted", "check_failed")
ERROR = "error"  # the run raised (or its worker died): not a verdict on the terrain
STATUSES = (*VERDICTS, ERROR)
NUMBERS = ("paces", "distance_m", "mean_stride_m", "min_stability_margin_m")

# One run at a time in a process: a Dask worker may run tasks in several threads, and the
# planners' caches are per process (start workers with --nthreads 1 to use every core).
_ONE_AT_A_TIME = threading.Lock()
_PREPARED: list = []  # the optimiser's parameters whose problems this process has built


def one_line(text: str) -> str:
    """``text`` on one line (a row is one line of sweep.csv)."""
    return " ".join(str(text).split())


def row_key(row: dict) -> tuple[str, str, str]:
    """The :attr:`Task.key` of the task whose row ``row`` is."""
    return row["method"], row["value"], row["seed"]


def _cell(value) -> str:
    """A number as sweep.csv writes it: empty where undefined (NaN, infinite)."""
    if isinstance(value, float) and not math.isfinite(value):
        return ""
    return str(value)


def error_row(task: Task, exc: BaseException | str, wall_time_s: float = 0.0) -> dict:
    """The row of a run that raised ``exc`` (or failed as ``exc`` says)."""
    reason = exc if isinstance(exc, str) else f"{type(exc).__name__}: {exc}"
    return _row(task, ERROR, one_line(reason), {}, wall_time_s)


def _row(task: Task, status: str, reason: str, numbers: dict, wall_time_s: float) -> dict:
    method, value, seed = task.key
    row = {"method": method, "family": task.family, "value": value, "seed": seed,
           "status": status, "reason": reason}
    row.update({k: _cell(numbers[k]) if k in numbers else "" for k in NUMBERS})
    row["wall_time_s"] = _cell(round(wall_time_s, 4))
    return row


def task_loads(task: Task):
    """The :class:`~ptinto_opt.statics.loads.Loads` of ``task``."""
    from ptinto_opt.statics.loads import Loads

    payload, at, mu = task.loads
    return Loads.of(payload_kg=payload, payload_at=at, mu=mu)


def planner_params(task: Task):
    """The optimiser's parameters of ``task``: its payload in the planner's margin, and
    no routes: a sweep measures crossing the obstacle, not walking around the grid."""
    from ptinto_opt.planners.optimiser import PlannerParams  # deferred: casadi
    from ptinto_opt.planners.optimiser.params import Routing

    return PlannerParams(routing=Routing(routes=False), loads=task_loads(task))


def _prepare_once(params) -> None:
    """Build (or load) the optimiser's problems before the first optimised run of this
    process, outside its planning time."""
    if params not in _PREPARED:
        from ptinto_opt.planners.optimiser import prepare  # deferred: casadi

        prepare(params)
        _PREPARED.append(params)


def _certified(task: Task) -> dict:
    from ptinto_opt.planners.methods import run_method
    from ptinto_opt.runs.export import certified_summary
    from ptinto_opt.terrain.ground import load_terrain

    terrain = load_terrain(task.terrain_spec)
    goal = {} if task.goal_x is None else {"goal_x": task.goal_x}
    if task.method == "optimised":
        params = planner_params(task)
        _prepare_once(params)
        goal["params"] = params
    return certified_summary(run_method(task.method, terrain, **goal), terrain,
                             task_loads(task))


def run_task(task: Task) -> dict:
    """The row of ``task``: planned, certified by the checker (a trajectory it refuses is
    ``check_failed``, its first problem the reason), or ``error`` if anything raised."""
    with _ONE_AT_A_TIME:
        t0 = time.perf_counter()
        try:
            record = _certified(task)
        except Exception as exc:  # a failing run is a row, never the end of the sweep
            return error_row(task, exc, time.perf_counter() - t0)
    reason = record["reason"]
    if record["status"] == "check_failed":
        reason = (f"the checker refused the trajectory: {record['checker_problems'][0]} "
                  f"(the planner said {record['planner_status']}: {reason})")
    return _row(task, record["status"], one_line(reason), record, record["wall_time_s"])
