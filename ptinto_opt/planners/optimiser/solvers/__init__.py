"""The solver stack: a declarative NLP, its compiled dense evaluations, the interior-point
method, Ipopt, and their composition."""

from ptinto_opt.planners.optimiser.solvers.ipm import IPMOptions
from ptinto_opt.planners.optimiser.solvers.nlp import NLPBuilder, Problem, Solution
from ptinto_opt.planners.optimiser.solvers.solvers import (
           Fallback,
           InteriorPoint,
           IPMFailure,
           Ipopt,
           Solver,
           default_solver,
           solve,
)

__all__ = ["Fallback", "IPMFailure", "IPMOptions", "InteriorPoint", "Ipopt", "NLPBuilder",
           "Problem", "Solution", "Solver", "default_solver", "solve"]
