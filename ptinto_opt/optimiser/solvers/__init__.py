"""The solver stack: a declarative NLP, its compiled dense evaluations, the interior-point
method, Ipopt, and their composition."""

from .nlp import NLPBuilder, Problem, Solution
from .solvers import Fallback, InteriorPoint, Ipopt, Solver, default_solver, solve

__all__ = ["Fallback", "InteriorPoint", "Ipopt", "NLPBuilder", "Problem", "Solution",
           "Solver", "default_solver", "solve"]
