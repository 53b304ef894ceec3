"""The dense interior-point method: known answers, honest failures, Ipopt agreement."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from ptinto_opt.errors import EvaluationError, NoSolutionFound
from ptinto_opt.planners.optimiser.params import PlannerParams, SolverParams
from ptinto_opt.planners.optimiser.planner import plan
from ptinto_opt.planners.optimiser.solvers import Fallback, InteriorPoint, Ipopt, NLPBuilder, solve
from ptinto_opt.planners.optimiser.solvers import ipm as ipm_module
from ptinto_opt.planners.optimiser.solvers.evals import DenseEvals
from ptinto_opt.planners.optimiser.solvers.ipm import DenseIPM, IPMOptions, IPMResult
from ptinto_opt.planners.optimiser.variables import SCALAR, Var
from ptinto_opt.terrain.ground import load_terrain

INF = np.inf


def disc_problem():
    """min (x - a)^2 + (y - b)^2 over the unit disc, y <= 0.9: the answer is the
    projection of (a, b) onto the disc when it lies outside."""
    x = ca.SX.sym("x", 2)
    p = ca.SX.sym("p", 2)
    f = ca.sumsqr(x - p)
    g = ca.vertcat(ca.sumsqr(x), x[1])
    return DenseIPM(DenseEvals("disc", x, p, f, g, compile=False))


def test_projection_onto_the_disc_is_found():
    solver = disc_problem()
    r = solver.solve(np.zeros(2), np.array([2.0, 1.0]), np.full(2, -INF), np.full(2, INF),
                     np.array([-INF, -INF]), np.array([1.0, 0.9]))
    assert r.success, r.status
    np.testing.assert_allclose(r.x, np.array([2.0, 1.0]) / np.sqrt(5.0), atol=1e-5)
    assert r.iterations < 30


def test_active_variable_bound_is_respected():
    solver = disc_problem()
    r = solver.solve(np.zeros(2), np.array([2.0, 1.0]), np.array([-INF, -INF]),
                     np.array([0.5, INF]), np.array([-INF, -INF]), np.array([1.0, 0.9]))
    assert r.success, r.status
    np.testing.assert_allclose(r.x, [0.5, np.sqrt(0.75)], atol=1e-5)


def test_a_warm_start_from_a_nearby_optimum_converges_faster_to_the_same_answer():
    solver = disc_problem()
    bounds = (np.full(2, -INF), np.full(2, INF), np.array([-INF, -INF]), np.array([1.0, 0.9]))
    first = solver.solve(np.zeros(2), np.array([2.0, 1.0]), *bounds)
    assert first.success and first.lam is not None
    # The disc constraint holds at the optimum: its multiplier is non-zero, with CasADi's
    # sign (positive at an upper bound).
    assert first.lam[0] > 0.1
    target = np.array([2.0, 1.1])
    cold = solver.solve(np.zeros(2), target, *bounds)
    warm = solver.solve(first.x, target, *bounds, lam0=first.lam)
    assert cold.success and warm.success
    np.testing.assert_allclose(warm.x, target / np.linalg.norm(target), atol=1e-5)
    np.testing.assert_allclose(warm.x, cold.x, atol=1e-5)
    assert warm.iterations < cold.iterations


def test_a_warm_start_at_the_optimum_itself_is_accepted_at_once():
    # The multipliers' signs matter: the wrong ones would start far from the optimum.
    solver = disc_problem()
    bounds = (np.full(2, -INF), np.full(2, INF), np.array([-INF, -INF]), np.array([1.0, 0.9]))
    first = solver.solve(np.zeros(2), np.array([2.0, 1.0]), *bounds)
    again = solver.solve(first.x, np.array([2.0, 1.0]), *bounds, lam0=first.lam)
    assert again.success and again.iterations <= 1 < first.iterations


def test_fast_and_ipopt_multipliers_agree_in_sign_and_size(monkeypatch):
    monkeypatch.setenv("PTINTO_OPT_COMPILE", "0")
    nlp = NLPBuilder()
    x = nlp.variable("x", 2, Var(SCALAR))
    nlp.constrain("sum", x[0] + x[1], "bounded per test")
    nlp.minimize(ca.sumsqr(x - ca.DM([-1.0, 3.0])))
    prob = nlp.build(fast_name="signs_case")
    # x0 >= 0 holds at a lower bound (x); x0 + x1 <= 2 at an upper bound (g).
    prob.set_bounds("x", [0.0, -INF], [INF, INF])
    prob.bound_constraint("sum", -INF, 2.0)
    fast, slow = solve(prob), solve(prob, Ipopt())
    assert fast.solver == "ipm" and slow.solver == "ipopt"
    np.testing.assert_allclose(fast.x, slow.x, atol=1e-5)
    assert fast.lam[0] > 0.1 and fast.lam[1] < -0.1  # upper on g: +, lower on x: -
    np.testing.assert_allclose(fast.lam, slow.lam, atol=1e-4)


def test_multipliers_of_the_wrong_size_mean_a_cold_start():
    solver = disc_problem()
    bounds = (np.full(2, -INF), np.full(2, INF), np.array([-INF, -INF]), np.array([1.0, 0.9]))
    cold = solver.solve(np.zeros(2), np.array([2.0, 1.0]), *bounds)
    other = solver.solve(np.zeros(2), np.array([2.0, 1.0]), *bounds, lam0=np.ones(3))
    assert other.success and other.iterations == cold.iterations


def test_an_infeasible_problem_is_reported_not_solved():
    solver = disc_problem()
    # x^2 + y^2 <= 1 and y >= 2 cannot both hold.
    r = solver.solve(np.zeros(2), np.zeros(2), np.full(2, -INF), np.full(2, INF),
                     np.array([-INF, 2.0]), np.array([1.0, INF]))
    assert not r.success


def test_a_stall_far_from_feasible_proves_nothing():
    # The stall above ends violating y >= 2 by a lot, yet only empty bounds are proof:
    # the planner then asks Ipopt (docs/optimiser.md, "Solving").
    solver = disc_problem()
    r = solver.solve(np.zeros(2), np.zeros(2), np.full(2, -INF), np.full(2, INF),
                     np.array([-INF, 2.0]), np.array([1.0, INF]))
    assert not r.success and r.violation > 0.1 and not r.infeasible
    empty = solver.solve(np.zeros(2), np.zeros(2), np.full(2, -INF), np.full(2, INF),
                         np.array([-INF, 2.0]), np.array([1.0, 1.5]))
    assert not empty.success and empty.infeasible


class Refuses:
    """A solver that never solves (the Solver interface, for Fallback)."""

    name = "refuses"
    takes_multipliers = False

    def solve(self, problem, lam0=None):
        raise NoSolutionFound("refused")


def disc_nlp(name: str, target: tuple[float, float]):
    nlp = NLPBuilder()
    x = nlp.variable("x", 2, Var(SCALAR))
    nlp.constrain("disc", ca.sumsqr(x), "bounded per test")
    nlp.minimize(ca.sumsqr(x - ca.DM(list(target))))
    prob = nlp.build(fast_name=name)
    prob.bound_constraint("disc", -INF, 1.0)
    return prob


def test_a_feasible_stall_is_kept_where_the_other_solver_gives_nothing(monkeypatch):
    monkeypatch.setenv("PTINTO_OPT_COMPILE", "0")
    prob = disc_nlp("stall_case", (2.0, 1.0))
    short = InteriorPoint(IPMOptions(max_iter=3))  # its third iterate is feasible
    with pytest.raises(NoSolutionFound, match="iteration limit") as stalled:
        short.solve(prob)
    kept = stalled.value.feasible
    assert kept is not None and prob.violation(np.array([kept["x"] @ kept["x"]])) == 0.0
    sol = Fallback(short, Refuses()).solve(prob)
    np.testing.assert_array_equal(sol.x, kept.x)
    # Not optimal: the projection of (2, 1) onto the disc is further on.
    assert np.linalg.norm(sol["x"] - np.array([2.0, 1.0]) / np.sqrt(5.0)) > 1e-3
    # The other solver's answer wins where it has one.
    assert Fallback(short, Ipopt()).solve(prob).solver == "ipopt"


def test_an_infeasible_stall_keeps_nothing(monkeypatch):
    monkeypatch.setenv("PTINTO_OPT_COMPILE", "0")
    prob = disc_nlp("stall_far_case", (0.0, 0.0))
    prob.lbx[:] = 2.0  # x'x >= 8 against x'x <= 1: no feasible point, bounds not empty
    with pytest.raises(NoSolutionFound) as failed:
        InteriorPoint(IPMOptions(max_iter=2)).solve(prob)
    assert getattr(failed.value, "feasible", None) is None
    with pytest.raises(NoSolutionFound, match="refused"):
        Fallback(InteriorPoint(IPMOptions(max_iter=2)), Refuses()).solve(prob)


def test_a_problem_without_inequalities_is_left_to_ipopt():
    solver = disc_problem()
    r = solver.solve(np.zeros(2), np.zeros(2), np.full(2, -INF), np.full(2, INF),
                     np.full(2, -INF), np.full(2, INF))
    assert not r.success and "no inequalities" in r.status


def test_equality_constraints_are_left_to_ipopt():
    solver = disc_problem()
    r = solver.solve(np.zeros(2), np.zeros(2), np.full(2, -INF), np.full(2, INF),
                     np.array([1.0, -INF]), np.array([1.0, 0.9]))
    assert not r.success and "equality" in r.status


def test_problem_falls_back_to_ipopt_when_the_fast_try_fails(monkeypatch, tmp_path):
    monkeypatch.setenv("PTINTO_OPT_COMPILE", "0")
    nlp = NLPBuilder()
    x = nlp.variable("x", 2, Var(SCALAR))
    nlp.constrain("disc", ca.sumsqr(x), "bounded per test")
    nlp.minimize(ca.sumsqr(x - ca.DM([2.0, 1.0])))
    prob = nlp.build(fast_name="fallback_case")
    prob.bound_constraint("disc", -INF, 1.0)
    assert solve(prob).solver == "ipm" and "fallbacks" not in prob.cache

    def fail(self, *args):
        return IPMResult(np.zeros(2), np.nan, np.zeros(1), 0, False, "forced failure")

    monkeypatch.setattr(ipm_module.DenseIPM, "solve", fail)
    sol = solve(prob)
    assert sol.solver == "ipopt" and prob.cache["fallbacks"] == 1
    with pytest.raises(NoSolutionFound, match="forced failure"):
        solve(prob, InteriorPoint())

    def crash(self, *args):
        raise ZeroDivisionError("inside the fast solver")

    monkeypatch.setattr(ipm_module.DenseIPM, "solve", crash)
    # An arithmetic failure of the method is a failed fast try, not an error.
    assert solve(prob, Fallback(InteriorPoint(), Ipopt())).solver == "ipopt"
    np.testing.assert_allclose(sol["x"], np.array([2.0, 1.0]) / np.sqrt(5.0), atol=1e-5)


@pytest.mark.parametrize("error", [EvaluationError("fallback_case_all: broken"),
                                   TypeError("a bug")])
def test_a_broken_evaluation_is_an_error_not_a_fallback_to_ipopt(monkeypatch, error):
    """Swallowed, it would make every fast solve 'fail' and Ipopt plan instead."""
    monkeypatch.setenv("PTINTO_OPT_COMPILE", "0")
    nlp = NLPBuilder()
    x = nlp.variable("x", 2, Var(SCALAR))
    nlp.constrain("disc", ca.sumsqr(x), "bounded per test")
    nlp.minimize(ca.sumsqr(x - ca.DM([2.0, 1.0])))
    prob = nlp.build(fast_name="broken_case")
    prob.bound_constraint("disc", -INF, 1.0)

    def broken(*args):
        raise error

    monkeypatch.setattr(prob.evals, "derivatives", broken)
    with pytest.raises(type(error), match=str(error)):
        solve(prob, Fallback(InteriorPoint(), Ipopt()))
    assert "fallbacks" not in prob.cache


@pytest.mark.parametrize("terrain", ["flat", "paper"])
def test_fast_planner_matches_the_ipopt_planner(terrain):
    t = load_terrain(terrain)
    fast = plan(t, max_paces=3)
    slow = plan(t, max_paces=3, params=PlannerParams(solver=SolverParams(sequence=("ipopt",))))
    assert fast.extra["ipopt_solves"] < fast.extra["solves"]
    # Both solve the same problems to Ipopt's tolerance: the same paces, within 5 mm.
    assert fast.paces == slow.paces
    np.testing.assert_allclose(fast.trajectory.body_pos[-1], slow.trajectory.body_pos[-1],
                               atol=5e-3)


def test_without_compiled_code_the_method_runs_on_numpy(monkeypatch):
    from ptinto_opt.planners.optimiser.solvers import ipm_kernel

    monkeypatch.setenv("PTINTO_OPT_COMPILE", "0")
    assert ipm_kernel.kernel() is None
    r = disc_problem().solve(np.zeros(2), np.array([2.0, 1.0]), np.full(2, -INF),
                             np.full(2, INF), np.array([-INF, -INF]), np.array([1.0, 0.9]))
    assert r.success, r.status
