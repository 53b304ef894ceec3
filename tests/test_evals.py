"""Dense evaluations: equal to CasADi's own functions, compiled once and cached."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from ptinto_opt.planners.optimiser.solvers import evals
from ptinto_opt.planners.optimiser.solvers.evals import DenseEvals


def small_nlp():
    x = ca.SX.sym("x", 3)
    p = ca.SX.sym("p", 2)
    f = (x[0] - p[0]) ** 2 + ca.sin(x[1]) * x[2] + p[1] * x[2] ** 3
    g = ca.vertcat(x[0] * x[1], ca.exp(x[2]) - x[0], ca.atan2(x[1], 1 + x[0] ** 2))
    return x, p, f, g


HAVE_CC = evals.compiler() is not None  # the CI machine has gcc (the test below needs it)


@pytest.mark.parametrize("compiled", [False, True])
def test_values_and_derivatives_match_casadi_and_finite_differences(compiled, tmp_path,
                                                                      monkeypatch):
    monkeypatch.setenv("PTINTO_OPT_CACHE", str(tmp_path))
    x, p, f, g = small_nlp()
    ev = DenseEvals("small", x, p, f, g, compile=compiled)
    assert ev.wait() is (compiled and HAVE_CC)
    rng = np.random.default_rng(3)
    ref = ca.Function("ref", [x, p], [f, g])
    for _ in range(5):
        xv, pv, lam = rng.normal(size=3), rng.normal(size=2), rng.normal(size=3)
        fv, gv, gf, jg, hl = ev.derivatives(xv, pv, lam)
        fr, gr = ref(xv, pv)
        assert fv == pytest.approx(float(fr), abs=1e-12)
        np.testing.assert_allclose(gv, gr.full().ravel(), atol=1e-12)
        assert ev.fg(xv, pv)[0] == pytest.approx(fv, abs=1e-12)
        eps = 1e-6
        for k in range(3):
            dx = np.zeros(3)
            dx[k] = eps
            fp, gp = ev.fg(xv + dx, pv)
            fm, gm = ev.fg(xv - dx, pv)
            assert gf[k] == pytest.approx((fp - fm) / (2 * eps), abs=1e-6)
            np.testing.assert_allclose(jg[:, k], (gp - gm) / (2 * eps), atol=1e-6)
            # Hessian of the Lagrangian f + lam.g: central differences of its gradient.
            gfp = ev.derivatives(xv + dx, pv, lam)
            gfm = ev.derivatives(xv - dx, pv, lam)
            col = ((gfp[2] + gfp[3].T @ lam) - (gfm[2] + gfm[3].T @ lam)) / (2 * eps)
            np.testing.assert_allclose(hl[:, k], col, atol=1e-5)
        np.testing.assert_allclose(hl, hl.T, atol=1e-12)


def test_curvature_free_constraints_are_left_out_of_the_hessian_only():
    x, p, f, g = small_nlp()
    full = DenseEvals("small", x, p, f, g, compile=False)
    lean = DenseEvals("small", x, p, f, g, compile=False, no_curvature=(1,))
    rng = np.random.default_rng(5)
    xv, pv, lam = rng.normal(size=3), rng.normal(size=2), rng.normal(size=3)
    a, b = full.derivatives(xv, pv, lam), lean.derivatives(xv, pv, lam)
    for va, vb in zip(a[:4], b[:4], strict=True):  # values, gradient, Jacobian: unchanged
        np.testing.assert_array_equal(va, vb)
    # The difference is lam_1 times the second constraint's Hessian, exp(x2) at (2, 2).
    expected = np.zeros((3, 3))
    expected[2, 2] = lam[1] * np.exp(xv[2])
    np.testing.assert_allclose(a[4] - b[4], expected, atol=1e-12)


def test_the_cached_library_depends_on_which_constraints_are_curvature_free(tmp_path, monkeypatch):
    monkeypatch.setenv("PTINTO_OPT_CACHE", str(tmp_path))
    x, p, f, g = small_nlp()
    assert DenseEvals("small", x, p, f, g, compile=True).wait() is HAVE_CC
    assert DenseEvals("small", x, p, f, g, compile=True, no_curvature=(1,)).wait() is HAVE_CC
    assert len(list(tmp_path.glob("small-*.so"))) == (2 if HAVE_CC else 0)


def test_library_is_compiled_once_and_then_loaded_from_the_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("PTINTO_OPT_CACHE", str(tmp_path))
    x, p, f, g = small_nlp()
    first = DenseEvals("small", x, p, f, g, compile=True)
    assert first.wait() and first.built
    libs = list(tmp_path.glob("small-*.so"))
    assert len(libs) == 1
    again = DenseEvals("small", x, p, f, g, compile=True)
    assert again.wait() and not again.built  # loaded: nothing derived, nothing compiled
    assert list(tmp_path.glob("small-*.so")) == libs
    # A different problem gets a different library, never the stale one.
    assert DenseEvals("small", x, p, f + x[0], g, compile=True).wait()
    assert len(list(tmp_path.glob("small-*.so"))) == 2


def test_without_a_compiler_evaluations_are_interpreted_with_a_warning(tmp_path,
                                                                       monkeypatch):
    monkeypatch.setenv("PTINTO_OPT_CACHE", str(tmp_path))
    monkeypatch.delenv("CC", raising=False)
    monkeypatch.setenv("PATH", str(tmp_path / "no-programs"))  # no gcc, no cc
    x, p, f, g = small_nlp()
    with pytest.warns(UserWarning, match="no C compiler"):
        ev = DenseEvals("small", x, p, f, g, compile=True)
        assert not ev.wait()
    assert ev.fg(np.ones(3), np.ones(2))[0] == pytest.approx(
        float(ca.Function("r", [x, p], [f])(np.ones(3), np.ones(2))))
    assert not list(tmp_path.glob("*.so"))


def test_compilation_can_be_switched_off_by_environment(tmp_path, monkeypatch):
    monkeypatch.setenv("PTINTO_OPT_CACHE", str(tmp_path))
    monkeypatch.setenv("PTINTO_OPT_COMPILE", "0")
    x, p, f, g = small_nlp()
    assert not DenseEvals("small", x, p, f, g).wait()
    assert not list(tmp_path.glob("*.so"))
