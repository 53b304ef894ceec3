"""Solvers of a built :class:`~.nlp.Problem`, behind one small interface.

A solver's ``solve(problem, lam0)`` starts from ``problem.x0`` and returns a feasible
:class:`~.nlp.Solution` or raises :class:`~ptinto_opt.errors.NoSolutionFound`.
:class:`InteriorPoint` is the dense method of :mod:`.ipm` on the problem's compiled
evaluations, :class:`Ipopt` CasADi's Ipopt, and :class:`Fallback` tries one, then the other.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import casadi as ca
import numpy as np

from ptinto_opt.errors import NoSolutionFound
from ptinto_opt.interrupts import held_interrupts
from ptinto_opt.planners.optimiser.solvers.ipm import DenseIPM, IPMOptions
from ptinto_opt.planners.optimiser.solvers.nlp import Problem, Solution


class Solver(Protocol):
    name: str
    takes_multipliers: bool  # whether ``lam0`` warm-starts it

    def solve(self, problem: Problem, lam0: np.ndarray | None = None) -> Solution: ...


class IPMFailure(NoSolutionFound):
    """The interior-point method's failure; ``infeasible``: whether it is evidence that
    the problem has no feasible point (:attr:`.ipm.IPMResult.infeasible`), else another
    solver may still solve it. ``feasible``: the last iterate as a solution where it
    meets every constraint (a stall short of optimality, not of feasibility): a caller
    keeps it where no other solver does better, so that no feasible point is dropped."""

    def __init__(self, message: str, infeasible: bool, feasible: Solution | None = None):
        super().__init__(message)
        self.infeasible = infeasible
        self.feasible = feasible


def _start(problem: Problem) -> np.ndarray:
    if np.any(problem.lbx > problem.ubx) or np.any(problem.lbg > problem.ubg):
        raise NoSolutionFound("empty bounds (a landing box smaller than the footprint)")
    return np.clip(problem.x0, problem.lbx, problem.ubx)


@dataclass(frozen=True)
class InteriorPoint:
    """The dense interior-point method; ``lam0`` (multipliers of (g, x), CasADi's signs,
    as in :attr:`Solution.lam` of a similar solve) warm-starts it."""

    options: IPMOptions = field(default_factory=IPMOptions)
    feas_tol: float = 1e-6
    name: str = "ipm"
    takes_multipliers: bool = True

    def solve(self, problem: Problem, lam0: np.ndarray | None = None) -> Solution:
        x0 = _start(problem)
        if problem.evals is None:
            raise NoSolutionFound("interior point: the problem has no dense evaluations")
        ipm = problem.cache.get(self)
        if ipm is None:
            ipm = problem.cache[self] = DenseIPM(problem.evals, self.options)
        try:  # an evaluation that fails is no numerical outcome: EvaluationError goes on
            r = ipm.solve(x0, problem.p, problem.lbx, problem.ubx, problem.lbg, problem.ubg,
                          lam0)
        except ArithmeticError as exc:  # a float overflowing in the method's own scalars
            raise IPMFailure(f"interior point: {type(exc).__name__}: {exc}", False) from None
        meets = (problem.violation(r.g) <= self.feas_tol and bool(np.all(np.isfinite(r.x)))
                 and np.isfinite(r.f))
        if not (r.success and meets):
            feasible = (problem.solution(r.x, r.f, r.iterations, self.name, None)
                        if meets and not r.infeasible else None)
            raise IPMFailure(f"interior point: {r.status}", r.infeasible, feasible)
        return problem.solution(r.x, r.f, r.iterations, self.name, r.lam)


@dataclass(frozen=True)
class Ipopt:
    """CasADi's Ipopt (built once per problem and options); it takes no multipliers.

    ``compiled``: on the problem's compiled evaluations (:attr:`.nlp.Problem.ipopt_evals`)
    where it has them, else on CasADi's interpreted ones. While they compile (a first run
    on a machine) it solves on the interpreted ones rather than wait."""

    max_iter: int = 300
    tol: float = 1e-5
    feas_tol: float = 1e-6
    name: str = "ipopt"
    takes_multipliers: bool = False
    compiled: bool = True

    def options(self) -> dict:
        return {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes",
                "ipopt.max_iter": self.max_iter, "ipopt.tol": self.tol,
                "ipopt.constr_viol_tol": 1e-8, "ipopt.mu_strategy": "adaptive",
                "ipopt.mu_init": 1e-2, "error_on_fail": False}

    def function(self, problem: Problem) -> ca.Function:
        """The solver of ``problem``: on its compiled evaluations once they are ready."""
        fn, provisional = problem.cache.get(self, (None, True))
        if provisional:  # not built yet, or interpreted while the library compiles
            ev = problem.ipopt_evals if self.compiled else None
            provisional = ev is not None and ev.compiling
            compiled = None if ev is None or provisional else ev.nlpsol("pace", self.options())
            if compiled is not None:
                fn = compiled
            elif fn is None:
                fn = ca.nlpsol("pace", "ipopt", problem.nlp, self.options())
            problem.cache[self] = (fn, provisional)
        return fn

    def solve(self, problem: Problem, lam0: np.ndarray | None = None) -> Solution:
        x0 = _start(problem)
        fn = self.function(problem)
        try:
            # Ipopt reports Ctrl-C as a failed solve (NonIpopt_Exception_Thrown, like other
            # errors): hold it until the solve returns, then raise KeyboardInterrupt.
            with held_interrupts():
                res = fn(x0=x0, p=problem.p, lbx=problem.lbx, ubx=problem.ubx,
                         lbg=problem.lbg, ubg=problem.ubg)
        except RuntimeError as exc:  # casadi reports evaluation failures this way
            raise NoSolutionFound(f"solver error: {str(exc).splitlines()[-1]}") from None
        stats = fn.stats()
        x = np.array(res["x"]).ravel()
        viol = problem.violation(np.array(res["g"]).ravel())
        if not np.all(np.isfinite(x)) or viol > self.feas_tol:
            raise NoSolutionFound(f"{stats.get('return_status', 'failed')} "
                                  f"(constraint violation {viol:.2e})")
        lam = np.concatenate([np.array(res["lam_g"]).ravel(), np.array(res["lam_x"]).ravel()])
        return problem.solution(x, float(res["f"]), int(stats.get("iter_count", -1)),
                                self.name, lam)


@dataclass(frozen=True)
class Fallback:
    """``first``, and where it fails, ``then`` from the same start (counted in
    ``problem.cache['fallbacks']``)."""

    first: Solver
    then: Solver

    @property
    def name(self) -> str:
        return f"{self.first.name}+{self.then.name}"

    @property
    def takes_multipliers(self) -> bool:
        return self.first.takes_multipliers

    def solve(self, problem: Problem, lam0: np.ndarray | None = None) -> Solution:
        try:
            return self.first.solve(problem, lam0)
        except NoSolutionFound as exc:
            problem.cache["fallbacks"] = problem.cache.get("fallbacks", 0) + 1
            feasible = getattr(exc, "feasible", None)
        try:
            return self.then.solve(problem, lam0)
        except NoSolutionFound:
            if feasible is None:
                raise
            return feasible


def default_solver(problem: Problem, ipopt: Ipopt | None = None) -> Solver:
    """The interior-point method first and Ipopt after, where ``problem`` has dense
    evaluations; else Ipopt."""
    ipopt = ipopt or Ipopt()
    return ipopt if problem.evals is None else Fallback(InteriorPoint(), ipopt)


def solve(problem: Problem, solver: Solver | None = None,
          lam0: np.ndarray | None = None) -> Solution:
    """Solve ``problem`` from its ``x0`` with ``solver`` (default :func:`default_solver`)."""
    return (solver or default_solver(problem)).solve(problem, lam0)
