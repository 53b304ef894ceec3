"""A small declarative NLP: named variables, parameters and constraint groups.

Problems are declared once (symbolically, with CasADi SX) and built into one Ipopt
``nlpsol``; every numeric datum that changes between solves (parameters, variable and
constraint bounds, the initial guess) is passed at solve time, so a pace's problem is
built once per run and re-solved warm-started. ``build`` returns an unsolved
:class:`Problem`; :meth:`Problem.solve` returns a :class:`Solution` or raises
:class:`~ptinto_opt.errors.NoSolutionFound`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ..errors import NoSolutionFound
from .evals import DenseEvals
from .ipm import DenseIPM


@dataclass
class _Stack:
    """Named blocks stacked into one vector: their expressions and where each sits."""

    exprs: list = field(default_factory=list)
    slices: dict[str, slice] = field(default_factory=dict)

    def push(self, name: str, expr: ca.SX) -> ca.SX:
        if name in self.slices:
            raise ValueError(f"{name!r} declared twice")
        start = len(self)
        self.exprs.append(expr)
        self.slices[name] = slice(start, start + expr.numel())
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

    def variable(self, name: str, n: int) -> ca.SX:
        return self.x.push(name, ca.SX.sym(name, n))

    def parameter(self, name: str, n: int) -> ca.SX:
        return self.p.push(name, ca.SX.sym(name, n))

    def constrain(self, name: str, expr: ca.SX, in_hessian: bool = True) -> None:
        """Add a constraint group ``lb <= expr <= ub``; the bounds are set per solve.

        ``in_hessian=False``: the fast solver's Hessian of the Lagrangian leaves out this
        group's second derivatives (Ipopt's keeps them)."""
        self.g.push(name, ca.vec(expr))
        if not in_hessian:
            self.no_curvature.append(name)

    def minimize(self, expr: ca.SX) -> None:
        self.objective = self.objective + expr

    def build(self, max_iter: int = 300, tol: float = 1e-5,
              fast_name: str | None = None) -> Problem:
        """The unsolved problem; ``fast_name`` (a C identifier naming its compiled
        evaluations) enables the dense interior-point first try."""
        x, p = ca.vertcat(*self.x.exprs), ca.vertcat(*self.p.exprs)
        g = ca.vertcat(*self.g.exprs)
        nlp = {"x": x, "p": p, "f": self.objective, "g": g}
        opts = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes",
                "ipopt.max_iter": max_iter, "ipopt.tol": tol,
                "ipopt.constr_viol_tol": 1e-8, "ipopt.mu_strategy": "adaptive",
                "ipopt.mu_init": 1e-2, "error_on_fail": False}
        ipm = None
        if fast_name is not None:
            rows = np.arange(len(self.g))
            skip = tuple(int(i) for n in self.no_curvature for i in rows[self.g.slices[n]])
            ipm = DenseIPM(DenseEvals(fast_name, x, p, self.objective, g, no_curvature=skip))
        return Problem(nlp, opts, dict(self.x.slices), dict(self.p.slices),
                       dict(self.g.slices), ipm)


@dataclass
class Solution:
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
    ipopt_options: dict
    x_groups: dict[str, slice]  # where each named block sits in x, p and g
    p_groups: dict[str, slice]
    g_groups: dict[str, slice]
    ipm: DenseIPM | None = None

    def __post_init__(self) -> None:
        nx, ng = self.nlp["x"].numel(), self.nlp["g"].numel()
        self.lbx = np.full(nx, -np.inf)
        self.ubx = np.full(nx, np.inf)
        self.lbg = np.full(ng, -np.inf)
        self.ubg = np.full(ng, np.inf)
        self.p = np.zeros(self.nlp["p"].numel())
        self.x0 = np.zeros(nx)
        self._ipopt: ca.Function | None = None
        self.fallbacks = 0  # fast tries that Ipopt had to take over

    @property
    def solver(self) -> ca.Function:
        """The Ipopt solver, built on first use (the fast path may never need it)."""
        if self._ipopt is None:
            self._ipopt = ca.nlpsol("pace", "ipopt", self.nlp, self.ipopt_options)
        return self._ipopt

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

    def solve(self, feas_tol: float = 1e-6, fallback: bool = True, fast: bool = True,
              lam0: np.ndarray | None = None) -> Solution:
        """Solve from ``x0``; raise NoSolutionFound unless the result is feasible.

        With the fast first try, ``fallback=False`` raises when it fails instead of
        handing the problem to Ipopt (for callers that have other options to try first);
        ``fast=False`` skips it (Ipopt alone). ``lam0``: multipliers of (g, x) to
        warm-start the fast try from (:attr:`Solution.lam` of a similar solve).
        """
        x0 = np.clip(self.x0, self.lbx, self.ubx)
        if np.any(self.lbx > self.ubx) or np.any(self.lbg > self.ubg):
            raise NoSolutionFound("empty bounds (a landing box smaller than the footprint)")
        if self.ipm is not None and fast:
            try:
                r = self.ipm.solve(x0, self.p, self.lbx, self.ubx, self.lbg, self.ubg,
                                   lam0)
                ok = (r.success and self._violation(r.g) <= feas_tol
                      and bool(np.all(np.isfinite(r.x))))
                status = r.status
            except Exception as exc:  # noqa: BLE001 - a failed fast try, whatever broke
                ok, status = False, f"{type(exc).__name__}: {exc}"
            if ok:
                return self._solution(r.x, r.f, r.iterations, "ipm", r.lam)
            if not fallback:
                raise NoSolutionFound(f"interior point: {status}")
            self.fallbacks += 1
        try:
            res = self.solver(x0=x0, p=self.p, lbx=self.lbx, ubx=self.ubx, lbg=self.lbg,
                              ubg=self.ubg)
        except RuntimeError as exc:  # casadi reports evaluation failures this way
            raise NoSolutionFound(f"solver error: {str(exc).splitlines()[-1]}") from None
        stats = self.solver.stats()
        x = np.array(res["x"]).ravel()
        viol = self._violation(np.array(res["g"]).ravel())
        if not np.all(np.isfinite(x)) or viol > feas_tol:
            raise NoSolutionFound(f"{stats.get('return_status', 'failed')} "
                                  f"(constraint violation {viol:.2e})")
        lam = np.concatenate([np.array(res["lam_g"]).ravel(), np.array(res["lam_x"]).ravel()])
        return self._solution(x, float(res["f"]), int(stats.get("iter_count", -1)), "ipopt",
                              lam)

    def _violation(self, g: np.ndarray) -> float:
        return max(0.0, float(np.max(np.concatenate([self.lbg - g, g - self.ubg, [0.0]]))))

    def _solution(self, x: np.ndarray, f: float, iterations: int, solver: str,
                  lam: np.ndarray | None) -> Solution:
        values = {n: x[sl] for n, sl in self.x_groups.items()}
        return Solution(values, x, f, iterations, solver, lam, self.p.copy())
