"""The planner's real pace problems (tests/data/pace_problems.npz, captured by
benchmarks/capture_pace_problems.py): the interior-point method succeeds where it did,
Ipopt agrees with its optima, Ipopt on compiled evaluations solves exactly as on
interpreted ones, and every failure Ipopt solves is one the planner sends to Ipopt for a
second opinion (none lost)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from ptinto_opt.errors import NoSolutionFound
from ptinto_opt.planners.optimiser.formulation import pace_problems
from ptinto_opt.planners.optimiser.params import Formulation, PlannerParams, SolverParams
from ptinto_opt.planners.optimiser.solvers import InteriorPoint, IPMFailure, Ipopt, evals
from ptinto_opt.robot.geometry import TRIPODS

DATA = Path(__file__).parent / "data" / "pace_problems.npz"
VECTORS = ("p", "lbx", "ubx", "lbg", "ubg", "x0", "lam0")


def _records() -> list[dict]:
    d = np.load(DATA)
    cut = {k: np.concatenate([[0], np.cumsum(d[f"{k}_n"])]) for k in VECTORS}
    out = []
    for i in range(len(d["ok"])):
        r = {k: d[k][cut[k][i]:cut[k][i + 1]] for k in VECTORS}
        r.update({k: d[k][i].item() for k in ("tripod", "samples", "ok", "f", "infeasible",
                                              "ipopt_ok", "ipopt_f", "terrain")})
        out.append(r)
    return out


def _problem(r: dict):
    tri = next(t for t in TRIPODS if t[0] == r["tripod"])
    prob = pace_problems(Formulation(samples=r["samples"]))[tri].problem
    for key in VECTORS[:-1]:
        setattr(prob, key, r[key].copy())
    return prob


@pytest.fixture(scope="module")
def outcomes() -> list[dict]:
    ipm = InteriorPoint()
    ipopt = Ipopt(max_iter=PlannerParams().solver.ipopt_max_iter)
    interpreted = Ipopt(max_iter=ipopt.max_iter, compiled=False)
    rows = []
    for r in _records():
        prob = _problem(r)
        lam0 = r["lam0"] if len(r["lam0"]) else None
        row = {"rec": r}
        try:
            row["ipm"] = ipm.solve(prob, lam0).objective
        except IPMFailure as exc:
            row["ipm"], row["infeasible"] = None, exc.infeasible
        # Compiled where a compiler exists: waited for, not solved on interpreted meanwhile.
        row["compiled"] = prob.ipopt_evals.wait()
        for key, solver in (("ipopt", ipopt), ("ipopt_interpreted", interpreted)):
            try:
                row[key] = solver.solve(prob).objective
            except NoSolutionFound:
                row[key] = None
        rows.append(row)
    return rows


@pytest.mark.slow
def test_the_set_holds_failures_of_both_kinds(outcomes):
    # Failures Ipopt solves too, and failures it does not (the recorded column
    # "infeasible" is a stall rule: stalls are not proofs of infeasibility).
    fails = [o for o in outcomes if o["ipm"] is None]
    assert len(outcomes) >= 40
    assert sum(o["ipopt"] is None for o in fails) >= 20
    assert sum(o["ipopt"] is not None for o in fails) >= 3


@pytest.mark.slow
def test_ipm_succeeds_exactly_where_it_did(outcomes):
    # Equal, not a superset: the method is unchanged; an improvement updates the set.
    assert [o["ipm"] is not None for o in outcomes] == [o["rec"]["ok"] for o in outcomes]
    for o in outcomes:
        if o["ipm"] is not None:
            assert o["ipm"] == pytest.approx(o["rec"]["f"], rel=1e-9, abs=1e-12)


@pytest.mark.slow
def test_ipopt_reaches_the_ipm_optima(outcomes):
    for o in outcomes:
        if o["ipm"] is not None:
            assert o["ipopt"] is not None, o["rec"]["terrain"]
            # Both stop at tol 1e-5: their optima agree to about that, scaled.
            assert o["ipopt"] == pytest.approx(o["ipm"], rel=1e-4, abs=1e-4)


@pytest.mark.slow
def test_ipopt_outcomes_as_recorded(outcomes):
    assert [o["ipopt"] is not None for o in outcomes] == [o["rec"]["ipopt_ok"]
                                                         for o in outcomes]


@pytest.mark.slow
def test_compiled_ipopt_solves_as_interpreted_ipopt(outcomes):
    compiling = evals.compile_enabled() and evals.compiler() is not None
    assert all(o["compiled"] is compiling for o in outcomes)
    assert ([o["ipopt"] is not None for o in outcomes]
            == [o["ipopt_interpreted"] is not None for o in outcomes])
    for o in outcomes:
        if o["ipopt"] is not None:
            assert o["ipopt"] == pytest.approx(o["ipopt_interpreted"], rel=1e-6, abs=1e-12)


@pytest.mark.slow
def test_no_stall_is_taken_as_infeasible(outcomes):
    # A stall proves nothing, however far from feasible: every failure of the set has
    # non-empty bounds, so each gets its second opinion.
    fails = [o for o in outcomes if o["ipm"] is None]
    assert fails and not any(o["infeasible"] for o in fails)
    assert sum(o["rec"]["infeasible"] for o in fails) >= 20  # stalls, each given a second opinion


def test_the_budget_is_not_negative():
    with pytest.raises(ValueError, match="second_opinions"):
        SolverParams(second_opinions=-1)


def test_the_compiled_kernel_iterates_as_numpy_does():
    """The interior-point method with its iterations' array work in the compiled kernel
    (solvers/ipm_kernel.c) and on numpy alone: the same outcome, iterations and optimum
    on every captured problem (the two sum in different orders: equal to rounding)."""
    from ptinto_opt.planners.optimiser.solvers import ipm, ipm_kernel

    if ipm_kernel.kernel() is None:
        pytest.skip("no compiled kernel here")
    for r in _records():
        prob = _problem(r)
        lam0 = r["lam0"] if len(r["lam0"]) else None
        args = (prob.x0, prob.p, prob.lbx, prob.ubx, prob.lbg, prob.ubg, lam0)
        fast = ipm.DenseIPM(prob.evals).solve(*args)
        slow = ipm.DenseIPM(prob.evals, use_kernel=False).solve(*args)
        assert (fast.success, fast.infeasible) == (slow.success, slow.infeasible)
        if slow.success:
            assert fast.iterations == slow.iterations
            np.testing.assert_allclose(fast.x, slow.x, rtol=0, atol=1e-8)
            np.testing.assert_allclose(fast.lam, slow.lam, rtol=1e-6, atol=1e-8)
            assert fast.f == pytest.approx(slow.f, rel=1e-12, abs=1e-12)
