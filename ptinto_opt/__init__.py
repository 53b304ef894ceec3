"""ptinto-opt: a constrained-optimisation gait planner for the PTinto hexapod.

Layout (what each part may import):

- ``geometry``, ``urdf``, ``model``: the robot (numbers, URDF, Pinocchio model). Import nothing
  of the package but each other.
- ``ground``: the block terrain. Imports ``geometry``.
- ``errors``, ``fileio``: the exception hierarchy; atomic file writes.
- ``trajectory``, ``run``, ``metrics``: states, trajectories, CSV/JSON export, run results,
  comparison numbers.
- ``checker``: the invariants of PTINTO.md section 5. Imports the above only.
- ``baseline``: the paper's stepwise method. Imports the above.
- ``optimiser``: CasADi section problems and the pace planner. Imports the above.
- ``viz``: pictures of trajectories. Imports the above, never a planner.
- ``movement``: movement lists, running either planner.
- ``cli``, ``optimiser_cli``: the ``ptinto-opt`` command; the only place that prints and sets
  exit codes.
"""

__version__ = "0.1.0"
