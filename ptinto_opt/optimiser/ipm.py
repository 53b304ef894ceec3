"""A dense primal-dual interior-point method for the planner's small NLPs.

A pace problem has ~25 variables and ~250 inequality constraints. Ipopt solves it in
10-20 iterations, but spends ~1 ms per iteration in its own bookkeeping (sparse KKT
factorisation, adaptive barrier updates) on top of the function evaluations. With this
few variables the Newton system condenses to a dense 25 x 25 matrix, so a textbook
method (Nocedal & Wright, ch. 19: slacks, Mehrotra predictor-corrector for the barrier
parameter, fraction-to-the-boundary rule, l1 merit line search, Hessian regularised
until its Cholesky factor exists) costs a fraction of that per iteration.

It solves ``min f(x)  s.t.  lbg <= g(x) <= ubg,  lbx <= x <= ubx`` (no equalities:
the planner has none) and reports failure instead of guessing: callers fall back to
Ipopt. Evaluations come from :mod:`ptinto_opt.optimiser.evals` (compiled when a C
compiler is available).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .evals import DenseEvals


@dataclass(frozen=True)
class IPMOptions:
    """Tolerances and limits of :class:`DenseIPM`.

    tol: dual infeasibility (scaled like Ipopt's) and complementarity at convergence.
    feas_tol: primal infeasibility at convergence [same units as g].
    max_iter: iterations before giving up.
    tau_min: least fraction-to-the-boundary factor.
    """

    tol: float = 1e-5
    feas_tol: float = 1e-8
    max_iter: int = 60
    tau_min: float = 0.99
    mu_init: float = 1e-1
    max_backtracks: int = 12


@dataclass(frozen=True)
class IPMResult:
    x: np.ndarray
    f: float
    g: np.ndarray
    iterations: int
    success: bool
    status: str


def _max_step(v: np.ndarray, dv: np.ndarray, tau: float) -> float:
    """Largest alpha in (0, 1] with v + alpha dv >= (1 - tau) v (v > 0)."""
    neg = dv < 0
    if not np.any(neg):
        return 1.0
    return float(min(1.0, np.min(-tau * v[neg] / dv[neg])))


class DenseIPM:
    """Interior-point solver of one problem's :class:`DenseEvals`."""

    def __init__(self, evals: DenseEvals, options: IPMOptions = IPMOptions()):
        self.evals = evals
        self.opt = options

    def solve(self, x0, p, lbx, ubx, lbg, ubg) -> IPMResult:
        """Solve from ``x0`` with parameters ``p`` and the bounds (numpy vectors)."""
        # Diverging iterates overflow on their way to an honest failure: no warnings.
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
            return self._solve(x0, p, lbx, ubx, lbg, ubg)

    def _solve(self, x0, p, lbx, ubx, lbg, ubg) -> IPMResult:
        o, ev = self.opt, self.evals
        x = np.asarray(x0, dtype=float).copy()
        p = np.asarray(p, dtype=float)
        nx = x.size
        gl = np.flatnonzero(np.isfinite(lbg))
        gu = np.flatnonzero(np.isfinite(ubg))
        xl = np.flatnonzero(np.isfinite(lbx))
        xu = np.flatnonzero(np.isfinite(ubx))
        if np.any(lbg[gl] >= ubg[gl]) or np.any(lbx[xl] >= ubx[xl]):
            return IPMResult(x, np.nan, np.full(len(lbg), np.nan), 0, False,
                             "equality or empty bounds (not handled)")
        ng = len(lbg)
        # The inequalities c(x) = [g - lbg; ubg - g; x - lbx; ubx - x] >= 0, in four
        # blocks; their Jacobian A = [J; -J; I; -I] (rows picked) is never formed.
        cuts = np.cumsum([0, len(gl), len(gu), len(xl), len(xu)])
        m = int(cuts[-1])
        lo_g, hi_g, lo_x, hi_x = lbg[gl], ubg[gu], lbx[xl], ubx[xu]

        def cons(g, xv):
            return np.concatenate([g[gl] - lo_g, hi_g - g[gu], xv[xl] - lo_x, hi_x - xv[xu]])

        def to_g(v):
            """A^T-style scatter of a vector over the inequalities onto (g, x)."""
            wg = np.zeros(ng)
            wg[gl] = v[cuts[0]:cuts[1]]
            wg[gu] -= v[cuts[1]:cuts[2]]
            wx = np.zeros(nx)
            wx[xl] = v[cuts[2]:cuts[3]]
            wx[xu] -= v[cuts[3]:]
            return wg, wx

        def at(jg, v):  # A^T v
            wg, wx = to_g(v)
            return jg.T @ wg + wx

        def a_dot(jg, d):  # A d
            jd = jg @ d
            return np.concatenate([jd[gl], -jd[gu], d[xl], -d[xu]])

        f, g, gf, jg = ev.fg_jac(x, p)
        if not (np.isfinite(f) and np.all(np.isfinite(g)) and np.all(np.isfinite(jg))
                and np.all(np.isfinite(gf))):
            return IPMResult(x, f, g, 0, False, "non-finite start")
        c = cons(g, x)
        s = np.maximum(c, o.mu_init)
        z = np.ones(m)
        delta = 0.0  # Hessian regularisation of the last iteration
        for it in range(o.max_iter):
            rd = gf - at(jg, z)
            rp = c - s
            mu = float(s @ z) / m
            sd = max(100.0, float(np.sum(np.abs(z))) / m) / 100.0
            if (np.max(np.abs(rd)) <= o.tol * sd and np.max(np.abs(rp)) <= o.feas_tol
                    and mu <= o.tol * sd):
                return IPMResult(x, f, g, it, True, "converged")
            lam, _ = to_g(z)  # multipliers of g in the Lagrangian f + lam.g
            h = ev.hess(x, p, -lam)
            if not np.all(np.isfinite(h)):
                return IPMResult(x, f, g, it, False, "non-finite Hessian")
            sig = z / s
            # A^T diag(sig) A: the two rows of a two-sided g constraint add up.
            sg = np.zeros(ng)
            sg[gl] = sig[cuts[0]:cuts[1]]
            sg[gu] += sig[cuts[1]:cuts[2]]
            sx = np.zeros(nx)
            sx[xl] = sig[cuts[2]:cuts[3]]
            sx[xu] += sig[cuts[3]:]
            kkt = h + jg.T @ (sg[:, None] * jg)
            kkt[np.diag_indices(nx)] += sx
            inv, delta = self._factor(kkt, delta)
            if inv is None:
                return IPMResult(x, f, g, it, False, "singular Newton system")

            def direction(rc, inv=inv, jg=jg, rd=rd, rp=rp, sig=sig):
                rhs = -rd - at(jg, sig * rp + rc / s)
                dx = inv.T @ (inv @ rhs)
                dz = -sig * (rp + a_dot(jg, dx)) - rc / s
                ds = -(rc + s * dz) / z
                return dx, ds, dz

            # Mehrotra: an affine step tells how far the barrier parameter can drop.
            dx, ds, dz = direction(s * z)
            ap, ad = _max_step(s, ds, 1.0), _max_step(z, dz, 1.0)
            mu_aff = float((s + ap * ds) @ (z + ad * dz)) / m
            sigma = min(1.0, (mu_aff / mu) ** 3)
            # Not below a tenth of the tolerance: a barrier parameter far below it only
            # degrades the conditioning of the Newton system.
            mu_t = max(sigma * mu, min(mu, o.tol / 10))
            dx, ds, dz = direction(s * z - mu_t + ds * dz)
            tau = max(o.tau_min, 1.0 - mu)
            ap, ad = _max_step(s, ds, tau), _max_step(z, dz, tau)
            # Filter-type acceptance (Waechter & Biegler) against the current point: a
            # trial point must reduce the infeasibility theta or the barrier objective
            # phi; close to feasibility a descent direction must give Armijo decrease.
            theta0 = float(np.sum(np.abs(rp)))
            phi0 = f - mu_t * float(np.sum(np.log(s)))
            dphi = float(gf @ dx - mu_t * np.sum(ds / s))
            theta_max = 1e4 * max(1.0, theta0)
            f_type = dphi < 0 and theta0 <= 1e-4 * max(1.0, theta_max / 1e4)
            for _ in range(o.max_backtracks):
                xt = x + ap * dx
                st = s + ap * ds
                ft, gt = ev.fg(xt, p)
                if np.isfinite(ft) and np.all(np.isfinite(gt)):
                    thetat = float(np.sum(np.abs(cons(gt, xt) - st)))
                    phit = ft - mu_t * float(np.sum(np.log(st)))
                    if thetat <= theta_max:
                        if f_type:
                            if phit <= phi0 + 1e-4 * ap * dphi:
                                break
                        elif thetat <= (1 - 1e-5) * theta0 or phit <= phi0 - 1e-5 * theta0:
                            break
                ap *= 0.5
            else:
                return IPMResult(x, f, g, it, False, f"line search failed (dual "
                                 f"{np.max(np.abs(rd)) / sd:.1e}, primal "
                                 f"{np.max(np.abs(rp)):.1e}, complementarity {mu:.1e})")
            x, s = xt, st
            z = z + ad * dz
            # Keep the multipliers within a band of the barrier's (Ipopt's kappa_sigma).
            mu_n = max(float(s @ z) / m, 1e-14)
            z = np.clip(z, mu_n / (1e10 * s), 1e10 * mu_n / s)
            f, g, gf, jg = ev.fg_jac(x, p)
            if not (np.all(np.isfinite(gf)) and np.all(np.isfinite(jg))):
                return IPMResult(x, f, g, it, False, "non-finite derivatives")
            c = cons(g, x)
        return IPMResult(x, f, g, o.max_iter, False, "iteration limit")

    @staticmethod
    def _factor(kkt: np.ndarray, last: float) -> tuple[np.ndarray | None, float]:
        """Inverse L^-1 of the Cholesky factor of kkt + delta I (so that solves are two
        products), with the least delta found (Ipopt's rule: none first, then from a
        third of the last one, growing eightfold)."""
        try:
            return np.linalg.inv(np.linalg.cholesky(kkt)), 0.0
        except np.linalg.LinAlgError:
            pass
        scale = max(1.0, float(np.max(np.abs(np.diag(kkt)))))
        delta = max(1e-8 * scale, last / 3.0) if last > 0 else 1e-4 * scale
        n = kkt.shape[0]
        for _ in range(30):
            try:
                return np.linalg.inv(np.linalg.cholesky(kkt + delta * np.eye(n))), delta
            except np.linalg.LinAlgError:
                delta *= 8.0
        return None, delta
