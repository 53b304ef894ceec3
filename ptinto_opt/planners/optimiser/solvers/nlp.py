"""A small declarative NLP: named variables, parameters and constraint groups.

A problem is declared once (CasADi SX) and built into an unsolved :class:`Problem`; every
number that changes between solves (parameters, bounds, the initial guess) is set at solve
time. Every variable and parameter is declared with its rules (an object the caller
defines; the planner's say how it moves and mirrors, its bounds and its guess): declaring
one without is an error. Solvers (:mod:`.solvers`) take a Problem and return a Solution.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from ptinto_opt.planners.optimiser.solvers.evals import DenseEvals, compile_enabled
from ptinto_opt.planners.optimiser.solvers.ipopt_evals import IpoptEvals


@dataclass
class _Stack:
    """Named blocks stacked into one vector: their expressions, where each sits, its rules."""

    exprs: list = field(default_factory=list)
    slices: dict[str, slice] = field(default_factory=dict)
    rules: dict[str, Any] = field(default_factory=dict)

    def push(self, name: str, expr: ca.SX, rules: Any) -> ca.SX:
        if name in self.slices:
            raise ValueError(f"{name!r} declared twice")
        start = len(self)
        self.exprs.append(expr)
        self.slices[name] = slice(start, start + expr.numel())
        self.rules[name] = rules
        return expr

    def __len__(self) -> int:
        return sum(e.numel() for e in self.exprs)


@dataclass
class NLPBuilder:
    """Collects variables, parameters, constraints and the objective."""

    x: _Stack = field(default_factory=_Stack)
    p: _Stack = field(default_factory=_Stack)
    g: _Stack = field(default_factory=_Stack)
    objective: ca.SX = field(default_factory=lambda: ca.SX(0))
    no_curvature: list[str] = field(default_factory=list)  # groups out of the fast Hessian

    def variable(self, name: str, n: int, rules: Any) -> ca.SX:
        return self.x.push(name, ca.SX.sym(name, n), _required(name, rules))

    def parameter(self, name: str, n: int, rules: Any) -> ca.SX:
        return self.p.push(name, ca.SX.sym(name, n), _required(name, rules))

    def constrain(self, name: str, expr: ca.SX, rules: Any, in_hessian: bool = True) -> None:
        """Add a constraint group ``lb <= expr <= ub``, its bounds set per solve from its
        ``rules``.

        ``in_hessian=False``: the fast solver's Hessian of the Lagrangian leaves out this
        group's second derivatives (Ipopt's keeps them)."""
        self.g.push(name, ca.vec(expr), _required(name, rules))
        if not in_hessian:
            self.no_curvature.append(name)

    def minimize(self, expr: ca.SX) -> None:
        self.objective = self.objective + expr

    def build(self, fast_name: str | None = None, ipopt_name: str | None = None,
              variant: bool = False, interpreted: bool = False) -> Problem:
        """The unsolved problem; ``fast_name`` (a C identifier naming its compiled
        evaluations) gives it the dense evaluations the interior-point method needs,
        ``ipopt_name`` (likewise) compiled evaluations for Ipopt; ``variant``: a problem
        variant (compiled as :func:`.evals.compile_enabled` says); ``interpreted``: never
        compiled (a problem solved too rarely to repay minutes of compilation)."""
        compile = compile_enabled(variant) and not interpreted
        x, p = ca.vertcat(*self.x.exprs), ca.vertcat(*self.p.exprs)
        g = ca.vertcat(*self.g.exprs)
        nlp = {"x": x, "p": p, "f": self.objective, "g": g}
        evals = None
        if fast_name is not None:
            rows = np.arange(len(self.g))
            skip = tuple(int(i) for n in self.no_curvature for i in rows[self.g.slices[n]])
            evals = DenseEvals(fast_name, x, p, self.objective, g, compile, skip)
        # Built second: the interior-point method's library, used first, compiles first.
        ipopt = None if ipopt_name is None else IpoptEvals(ipopt_name, nlp, compile)
        return Problem(nlp, dict(self.x.slices), dict(self.p.slices), dict(self.g.slices),
                       evals, dict(self.x.rules), dict(self.p.rules), dict(self.g.rules),
                       ipopt)


def _required(name: str, rules: Any) -> Any:
    if rules is None:
        raise ValueError(f"{name!r} declared without rules")
    return rules


@dataclass
class Solution:
    """A solved problem: values by variable group, the objective, how it was found."""

    values: dict[str, np.ndarray]
    x: np.ndarray
    objective: float
    iterations: int
    solver: str = "ipopt"  # which solver found it: "ipopt" or "ipm"
    lam: np.ndarray | None = None  # multipliers of (g, x), CasADi's signs
    p: np.ndarray | None = None  # the parameters it was solved with

    def __getitem__(self, name: str) -> np.ndarray:
        return self.values[name]


@dataclass
class Problem:
    """A built, unsolved NLP with named slices; bounds default to unbounded."""

    nlp: dict
    x_groups: dict[str, slice]  # where each named block sits in x, p and g
    p_groups: dict[str, slice]
    g_groups: dict[str, slice]
    evals: DenseEvals | None = None  # for the interior-point method
    x_rules: dict[str, Any] = field(default_factory=dict)
    p_rules: dict[str, Any] = field(default_factory=dict)
    g_rules: dict[str, Any] = field(default_factory=dict)
    ipopt_evals: IpoptEvals | None = None  # for Ipopt; without, CasADi's interpreted ones

    def __post_init__(self) -> None:
        nx, ng = self.nlp["x"].numel(), self.nlp["g"].numel()
        self.lbx = np.full(nx, -np.inf)
        self.ubx = np.full(nx, np.inf)
        self.lbg = np.full(ng, -np.inf)
        self.ubg = np.full(ng, np.inf)
        self.p = np.zeros(self.nlp["p"].numel())
        self.x0 = np.zeros(nx)
        self.cache: dict = {}  # what solvers build for this problem (Ipopt, the IPM)

    def x_slice(self, name: str) -> slice:
        """Where the variable group ``name`` sits in x."""
        return self.x_groups[name]

    def set_param(self, name: str, value) -> None:
        self.p[self.p_groups[name]] = np.ravel(value)

    def set_bounds(self, name: str, lb=-np.inf, ub=np.inf) -> None:
        sl = self.x_groups[name]
        self.lbx[sl], self.ubx[sl] = np.ravel(lb), np.ravel(ub)

    def set_initial(self, name: str, value) -> None:
        self.x0[self.x_groups[name]] = np.ravel(value)

    def bound_constraint(self, name: str, lb=-np.inf, ub=np.inf) -> None:
        sl = self.g_groups[name]
        self.lbg[sl], self.ubg[sl] = np.ravel(lb), np.ravel(ub)

    def violation(self, g: np.ndarray) -> float:
        """The largest violation of the constraint bounds by the values ``g``."""
        return max(0.0, float(np.max(np.concatenate([self.lbg - g, g - self.ubg, [0.0]]))))

    def solution(self, x: np.ndarray, f: float, iterations: int, solver: str,
                 lam: np.ndarray | None) -> Solution:
        values = {n: x[sl] for n, sl in self.x_groups.items()}
        return Solution(values, x, f, iterations, solver, lam, self.p.copy())
