"""The solver stack: a declarative NLP, its compiled dense evaluations, the interior-point
method, Ipopt, and their composition."""

from .nlp import NLPBuilder, Problem, Solution
from .solvers import Fallback, InteriorPoint, IPMFailure, Ipopt, Solver, default_solver, solve

__all__ = ["Fallback", "IPMFailure", "InteriorPoint", "Ipopt", "NLPBuilder", "Problem",
           "Solution", "Solver", "default_solver", "solve"]
