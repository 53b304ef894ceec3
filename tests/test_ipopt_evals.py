"""Ipopt on compiled evaluations: the same solves as on CasADi's interpreted ones, built
and cached like the interior-point method's, never waited for, and an interpreted
fallback that is warned about and counted (the captured pace problems:
test_captured_problems.py)."""

from __future__ import annotations

import os
import re
import subprocess
from pathlib import Path

import casadi as ca
import numpy as np
import pytest
from test_libcache import caught, forge, fresh_name, later_run

from ptinto_opt.planners.optimiser.solvers import Ipopt, NLPBuilder, evals, ipopt_evals
from ptinto_opt.planners.optimiser.solvers.ipopt_evals import IpoptEvals

pytestmark = pytest.mark.skipif(evals.compiler() is None, reason="needs a C compiler")
__all__ = ["later_run"]  # a fixture, used by name
INTERPRETED = Ipopt(compiled=False)


def small(objective_shift: float = 0.0):
    """A small NLP with bounds, built with compiled evaluations for Ipopt."""
    nlp = NLPBuilder()
    x = nlp.variable("x", 3, rules="free")
    w = nlp.parameter("w", 1, rules="value")
    nlp.minimize((x[0] - w) ** 2 + ca.sin(x[1]) * x[2] + x[2] ** 2 + objective_shift * x[1])
    nlp.constrain("c", ca.vertcat(x[0] * x[1], ca.exp(x[2]) - x[0]), rules="box")
    prob = nlp.build(ipopt_name="small_ipopt")
    prob.bound_constraint("c", -1, 1)
    prob.set_bounds("x", -5, 5)
    prob.set_initial("x", [0.1, 0.2, 0.3])
    prob.set_param("w", 1.5)
    return prob


def same_solve(prob) -> bool:
    a, b = Ipopt().solve(prob), INTERPRETED.solve(prob)
    return (a.iterations == b.iterations and a.objective == pytest.approx(b.objective, rel=1e-12)
            and np.allclose(a.x, b.x, atol=1e-12))


def loaded():
    prob = small()
    prob.ipopt_evals.wait()
    return prob


def ran_compiled(prob) -> bool:
    """Whether Ipopt's last solver of ``prob`` runs on the compiled library (for good)."""
    fn, provisional = prob.cache[Ipopt()]
    return not provisional and fn.get_function("nlp_hess_l").class_name() == "External"


@pytest.fixture
def cache(tmp_path, monkeypatch, later_run) -> Path:
    monkeypatch.setenv("PTINTO_OPT_CACHE", str(tmp_path / "cache"))
    return tmp_path / "cache"


def recorded(cache: Path) -> tuple[Path, Path]:
    (record,) = cache.glob("small_ipopt-*.sha256")
    return record, cache / record.read_text().split()[1]


def test_compiled_ipopt_solves_as_interpreted_ipopt(cache):
    prob = small()
    assert prob.ipopt_evals.wait() and prob.ipopt_evals.fallbacks == 0
    assert same_solve(prob) and ran_compiled(prob)
    # The interpreted solver is CasADi's SX one, as without compiled evaluations.
    fn, _ = prob.cache[INTERPRETED]
    assert fn.get_function("nlp_hess_l").class_name() == "SXFunction"


def test_the_expected_functions_are_those_an_ipopt_solver_evaluates(cache):
    prob = small()
    nlp = prob.nlp
    solver = ca.nlpsol("s", "ipopt", nlp)
    assert ipopt_evals.FUNCTIONS == ("nlp", *sorted(solver.get_function()))
    oracle = ca.Function("nlp", [nlp["x"], nlp["p"]], [nlp["f"], nlp["g"]])
    derived = IpoptEvals("small_ipopt", nlp, compile=False)._derived()
    assert [fn.name() for fn in derived] == list(ipopt_evals.FUNCTIONS)
    assert ipopt_evals.misfit(derived, oracle) is None
    assert ipopt_evals.misfit(derived[:-1] + [None], oracle) == "it has no function nlp_jac_g"


def test_while_the_library_compiles_ipopt_solves_interpreted_without_waiting(cache,
                                                                           tmp_path,
                                                                           monkeypatch):
    release = tmp_path / "release"
    held = tmp_path / "held-cc"  # a compiler that waits for `release` (at most 60 s)
    held.write_text(f"#!/bin/sh\nfor _ in $(seq 600); do [ -e {release} ] && break; "
                    f"sleep 0.1; done\nexec {evals.compiler()} \"$@\"\n")
    held.chmod(0o700)
    monkeypatch.setenv("CC", str(held))
    prob = small()
    try:
        assert prob.ipopt_evals.compiling
        first = Ipopt().solve(prob)  # returns while the compilation waits
        assert prob.ipopt_evals.compiling and not prob.ipopt_evals.compiled
        fn, provisional = prob.cache[Ipopt()]
        assert provisional and fn.get_function("nlp_hess_l").class_name() == "SXFunction"
    finally:
        release.touch()
    assert prob.ipopt_evals.wait()
    again = Ipopt().solve(prob)
    assert ran_compiled(prob) and prob.ipopt_evals.fallbacks == 0
    assert again.objective == pytest.approx(first.objective, rel=1e-12)


def test_a_library_that_cannot_be_built_leaves_interpreted_ipopt_counted(cache, monkeypatch):
    monkeypatch.setenv("CC", "false")  # a compiler that fails without a word
    prob, messages = caught(loaded)
    assert not prob.ipopt_evals.compiled and prob.ipopt_evals.fallbacks == 1
    assert same_solve(prob) and not ran_compiled(prob)
    assert len(messages) == 1 and re.fullmatch(
        rf"compiling {cache}/small_ipopt-\w+ failed \(the compiler exited with status 1\); "
        r"the optimiser uses interpreted evaluations \(slower\)", messages[0]), messages


def test_with_compilation_switched_off_ipopt_is_interpreted_and_nothing_counted(
        cache, monkeypatch):
    monkeypatch.setenv("PTINTO_OPT_COMPILE", "0")
    prob, messages = caught(lambda: small())
    assert not prob.ipopt_evals.wait() and prob.ipopt_evals.fallbacks == 0 and messages == []
    assert same_solve(prob) and not ran_compiled(prob)
    assert not cache.exists() or not list(cache.glob("*.so"))


def test_a_cached_library_is_loaded_without_compiling_and_a_changed_problem_gets_its_own(
        cache, later_run):
    first = small()
    assert first.ipopt_evals.wait() and first.ipopt_evals.built
    built = sorted(cache.iterdir())
    later_run()
    again = small()
    assert not again.ipopt_evals.built  # nothing differentiated, nothing compiled
    assert again.ipopt_evals.wait() and same_solve(again) and ran_compiled(again)
    assert sorted(cache.iterdir()) == built  # a build would have made a fresh library
    changed = small(objective_shift=0.5)
    assert changed.ipopt_evals.wait() and same_solve(changed)
    assert len(list(cache.glob("small_ipopt-*.sha256"))) == 2


def foreign_nlp_c(directory: Path) -> Path:
    """C of Ipopt's functions under their names but for another problem (x of 2, not 3)."""
    x, p = ca.SX.sym("x", 2), ca.SX.sym("p", 1)
    nlp = {"x": x, "p": p, "f": ca.sumsqr(x - p), "g": ca.vertcat(x[0] * x[1], x[1])}
    cg = ca.CodeGenerator("foreign.c", {"with_header": False})
    for fn in IpoptEvals("foreign", nlp, compile=False)._derived():
        cg.add(fn)
    cg.generate(str(directory) + os.sep)
    return directory / "foreign.c"


def test_a_foreign_library_is_refused_counted_and_rebuilt(cache, tmp_path, later_run):
    assert small().ipopt_evals.wait()
    later_run()
    record, lib = recorded(cache)
    foreign = fresh_name(record)
    source = foreign_nlp_c(tmp_path)
    subprocess.run([evals.compiler(), "-shared", "-fPIC", str(source), "-o", str(foreign)],
                   check=True)
    forge(record, foreign)  # its digest is right: only its shapes tell
    prob, messages = caught(loaded)
    assert not prob.ipopt_evals.compiled and prob.ipopt_evals.fallbacks == 1
    assert messages == [f"not using {foreign}: input 0 of its nlp is 2x1, not 3x1, so it was "
                        "built for another problem; the optimiser uses interpreted "
                        "evaluations (slower), and the next run rebuilds it"]
    assert same_solve(prob) and not ran_compiled(prob)
    assert not record.exists() and not foreign.exists()
    later_run()
    assert small().ipopt_evals.wait()  # rebuilt for the problem


def test_a_library_without_ipopts_functions_is_refused(cache, tmp_path, later_run):
    assert small().ipopt_evals.wait()
    later_run()
    record, _ = recorded(cache)
    other = fresh_name(record)
    x = ca.SX.sym("x", 3)
    cg = ca.CodeGenerator("other.c", {"with_header": False})
    cg.add(ca.Function("nlp_f", [x], [ca.sumsqr(x)]))
    cg.generate(str(tmp_path) + os.sep)
    subprocess.run([evals.compiler(), "-shared", "-fPIC", str(tmp_path / "other.c"), "-o",
                    str(other)], check=True)
    forge(record, other)
    prob, messages = caught(loaded)
    assert prob.ipopt_evals.fallbacks == 1 and same_solve(prob) and not ran_compiled(prob)
    assert messages == [f"not using {other}: it has no function nlp, so it was built for "
                        "another problem; the optimiser uses interpreted evaluations "
                        "(slower), and the next run rebuilds it"]
