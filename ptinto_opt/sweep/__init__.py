"""Sweeps: one terrain family over several values (and seeds) for several methods, one row
per run in a resumable store, a summary table and plots (``ptinto-opt sweep``).

:mod:`.tasks` (options and runs), :mod:`.row` (one run, in a worker), :mod:`.store` (the
sweep directory), :mod:`.executors` (local process pool or Dask cluster), :mod:`.report`
and :mod:`.plots` (summary.md, success.png, time.png), :mod:`.driver` (all of it).
Importing the package loads neither matplotlib nor dask nor a planner.
"""

from ptinto_opt.sweep.driver import SweepOutcome, run_sweep
from ptinto_opt.sweep.executors import DaskCluster, LocalPool, executor
from ptinto_opt.sweep.store import SweepStore
from ptinto_opt.sweep.tasks import SweepOptions, Task, sweep_options

__all__ = ["DaskCluster", "LocalPool", "SweepOptions", "SweepOutcome", "SweepStore", "Task",
           "executor", "run_sweep", "sweep_options"]
