"""A dense primal-dual interior-point method for the planner's small NLPs
(``min f(x)  s.t.  lbg <= g(x) <= ubg,  lbx <= x <= ubx``, no equalities), on the
dense evaluations of :mod:`.evals`; it reports failure instead of guessing (why it beats
Ipopt here, and how: docs/optimiser.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from scipy.linalg.lapack import dpotrf, dpotrs

from ptinto_opt.planners.optimiser.solvers import ipm_kernel
from ptinto_opt.planners.optimiser.solvers.evals import DenseEvals


@dataclass(frozen=True)
class IPMOptions:
    """Tolerances and limits of :class:`DenseIPM`.

    tol: dual infeasibility and largest complementarity product at convergence (both
        scaled like Ipopt's).
    feas_tol: largest constraint violation at convergence [same units as g].
    slack_tol: largest mismatch between the constraints and their slacks at convergence.
    max_iter: iterations before giving up.
    tau_min: least fraction-to-the-boundary factor.
    mu_init: least initial slack (multipliers start at 1, so the first barrier parameter
        is the mean slack).
    mu_warm: least initial slack and least complementarity product of a warm start
        (multipliers given): small, since the start is meant to be near an optimum.
    max_backtracks: step halvings a line search may take before the solve fails.
    """

    tol: float = 1e-5
    feas_tol: float = 1e-8
    slack_tol: float = 1e-6
    max_iter: int = 60
    tau_min: float = 0.99
    mu_init: float = 1e-1
    mu_warm: float = 1e-3
    max_backtracks: int = 12


@dataclass(frozen=True)
class IPMResult:
    """The last iterate (``x``, objective ``f``, constraints ``g``) and how it ended;
    ``lam``: the multipliers of (g, x) in CasADi's sign convention (negative where a
    lower bound holds), what :meth:`DenseIPM.solve` takes back as a warm start.

    ``infeasible``: the problem has no feasible point, proven: its bounds are empty. A
    stall (line search or iteration limit) proves nothing, however far its last iterate
    is from feasible (``violation``, the largest violation): the method has no
    feasibility restoration, and on random 0-30 cm ground Ipopt solves some problems it
    stalled on at violations of 1e-2 (docs/optimiser.md, "Solving")."""

    x: np.ndarray
    f: float
    g: np.ndarray
    iterations: int
    success: bool
    status: str
    lam: np.ndarray | None = None
    infeasible: bool = False
    violation: float = float("nan")


def _finite(f: float, *arrays: np.ndarray) -> bool:
    # NaN or inf anywhere makes the total non-finite.
    return math.isfinite(f + sum(float(a.sum()) for a in arrays))


def _max_step(v: np.ndarray, dv: np.ndarray, tau: float) -> float:
    """Largest alpha in (0, 1] with v + alpha dv >= (1 - tau) v (v > 0)."""
    worst = float((dv / v).min())  # the method, not np.min: a wrapper less per call
    return 1.0 if worst >= -tau else -tau / worst


@dataclass
class _Layout:
    """The kernel's arrays for one set of inequalities (ipm_kernel.c's P and D tables):
    ``views`` by name, with the addresses of x, xt and lam as ``x_at``, ``xt_at``,
    ``lam_at``; ``off`` the bounds' offsets, set per solve."""

    views: dict
    nums: np.ndarray
    off: np.ndarray
    pointers: int  # the address of P
    numbers: int  # the address of D
    keep: tuple  # arrays P points into

    @staticmethod
    def make(ng: int, nx: int, idx: np.ndarray, sign: np.ndarray,
             pattern: tuple[np.ndarray, np.ndarray]) -> _Layout:
        m = idx.size
        idx, sign, off = idx.astype(np.int64), sign.copy(), np.zeros(m)
        gptr, gcol = pattern
        # the inequalities' Jacobian by rows: a constraint's structural nonzeros, a bound's
        nnz = int(np.where(idx < ng, np.diff(gptr)[np.minimum(idx, ng - 1)], 1).sum())
        sizes = {"x": nx, "s": m, "z": m, "xt": nx, "st": m, "c": m, "a": nnz,
                 "L": nx * nx, "rd": nx, "rp": m, "sz": m, "sig": m, "sigrp": m, "dx": nx,
                 "ds": m, "dz": m, "rc": m, "tm": m, "tn": nx, "lam": ng + nx,
                 "K": nx * nx, "w": ng + nx, "gv": int(gptr[-1])}
        work = np.zeros(sum(sizes.values()))
        sparsity = np.zeros(nnz + m + 1, dtype=np.int64)  # columns, row starts
        at, views, start = work.ctypes.data, {}, 0
        addresses = [m, nx, ng, idx.ctypes.data, sign.ctypes.data, off.ctypes.data]
        for name in ipm_kernel.POINTERS[3:]:
            if name in sizes:
                views[name] = work[start:start + sizes[name]]
                views[name + "_at"] = at + 8 * start
                addresses.append(at + 8 * start)
                start += sizes[name]
            elif name == "cols":
                addresses += [sparsity.ctypes.data, sparsity.ctypes.data + 8 * nnz]
            elif name == "gptr":
                addresses += [gptr.ctypes.data, gcol.ctypes.data]
        table = np.array(addresses, dtype=np.int64)
        nums = np.zeros(len(ipm_kernel.NUMBERS))
        return _Layout(views, nums, off, table.ctypes.data, nums.ctypes.data,
                       (idx, sign, work, sparsity, table, gptr, gcol))


class DenseIPM:
    """Interior-point solver of one problem's :class:`DenseEvals`."""

    def __init__(self, evals: DenseEvals, options: IPMOptions = IPMOptions(),
                 use_kernel: bool = True):
        self.evals = evals
        self.opt = options
        self.use_kernel = use_kernel  # the compiled kernel where there is one
        self._layouts: dict[tuple, _Layout] = {}

    def solve(self, x0, p, lbx, ubx, lbg, ubg, lam0=None) -> IPMResult:
        """Solve from ``x0`` with parameters ``p`` and the bounds (numpy vectors);
        ``lam0``: multipliers of (g, x) to start from (:attr:`IPMResult.lam`, for
        example of a similar problem solved before), else a cold start."""
        # Diverging iterates overflow on their way to an honest failure: no warnings.
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
            return self._solve(x0, p, lbx, ubx, lbg, ubg, lam0)

    def _solve(self, x0, p, lbx, ubx, lbg, ubg, lam0) -> IPMResult:
        o, ev = self.opt, self.evals
        x = np.asarray(x0, dtype=float).copy()
        p = np.asarray(p, dtype=float)
        nx, ng = x.size, len(lbg)
        lo, hi = np.concatenate([lbg, lbx]), np.concatenate([ubg, ubx])
        if np.any(lo >= hi):
            return IPMResult(x, np.nan, np.full(ng, np.nan), 0, False,
                             "equality or empty bounds (not handled)",
                             infeasible=bool(np.any(lo > hi)))
        # Every finite bound of y = (g(x), x) is one inequality c_i = sign_i y[idx_i] +
        # off_i >= 0 (sign +1, off -lo for a lower bound; -1, +hi for an upper one), with
        # Jacobian A = sign * dy/dx[idx]. Few numpy calls per iteration: at this size
        # their overhead, not their arithmetic, is what an iteration costs.
        low, up = np.flatnonzero(np.isfinite(lo)), np.flatnonzero(np.isfinite(hi))
        idx = np.concatenate([low, up])
        sign = np.concatenate([np.ones(len(low)), -np.ones(len(up))])
        off = np.concatenate([-lo[low], hi[up]])
        m, ny = len(idx), ng + nx
        if m == 0:
            return IPMResult(x, np.nan, np.full(ng, np.nan), 0, False, "no inequalities")
        yt = np.empty(ny)

        def cons(g, xv):
            yt[:ng], yt[ng:] = g, xv
            return sign * yt[idx] + off

        def net(z):  # the multiplier of each y component, CasADi's signs
            return -np.bincount(idx, weights=sign * z, minlength=ny)

        if lam0 is not None and len(lam0) == ny:  # warm: each inequality's share
            z = np.maximum(-sign * np.asarray(lam0, dtype=float)[idx], 0.0)
            f, g = ev.fg(x, p)
            s = np.maximum(cons(g, x), o.mu_warm)
            z = np.maximum(z, o.mu_warm / s)
        else:
            z, s = np.ones(m), None
        # The kernel's layout needs constraints (bounds alone: numpy's path).
        k = ipm_kernel.kernel() if self.use_kernel and ng > 0 else None
        native = ipm_kernel.native(ev) if k is not None else None
        if native is not None:
            r = self._solve_kernel(k, native, x, p, ng, idx, sign, off, z, s, cons, net)
            if r is not None:
                return r
            # A compiled evaluation failed: the solve again from the start on numpy,
            # whose evaluations report the failure and fall back to interpreted ones.
        jy = np.zeros((ny, nx))  # dy/dx: the Jacobian of g above the identity
        jy[ng:] = np.eye(nx)
        f, g, gf, jg, h = ev.derivatives(x, p, net(z)[:ng])
        if not _finite(f, g, gf, jg, h):
            return IPMResult(x, f, g, 0, False, "non-finite start")
        c = cons(g, x)
        if s is None:
            s = np.maximum(c, o.mu_init)
        delta = 0.0  # Hessian regularisation of the last iteration
        for it in range(o.max_iter + 1):
            jy[:ng] = jg
            a = jy[idx]
            a *= sign[:, None]
            rd = gf - a.T @ z
            rp = c - s
            sz = s * z
            mu = float(sz.sum()) / m
            sd = max(1.0, float(z.sum()) / (100.0 * m))
            # Feasible (c >= -feas_tol) with slacks consistent to slack_tol: the slack
            # mismatch itself needs no more, only the constraints do.
            if (float(np.abs(rd).max()) <= o.tol * sd and -float(c.min()) <= o.feas_tol
                    and float(np.abs(rp).max()) <= o.slack_tol
                    and float(sz.max()) <= o.tol * sd):
                return IPMResult(x, f, g, it, True, "converged", net(z))
            if it == o.max_iter:
                break
            sig = z / s
            kkt = a.T @ (sig[:, None] * a)
            kkt += h
            chol, delta = self._factor(kkt, delta)
            if chol is None:
                return IPMResult(x, f, g, it, False, "singular Newton system")
            sig_rp = sig * rp

            def direction(rc, chol=chol, a=a, rd=rd, sig=sig, sig_rp=sig_rp, s=s, z=z):
                rcs = rc / s
                dx = dpotrs(chol, -rd - a.T @ (sig_rp + rcs), lower=1)[0]
                dz = -sig_rp - sig * (a @ dx) - rcs
                ds = -(rc + s * dz) / z
                return dx, ds, dz

            # Mehrotra: an affine step tells how far the barrier parameter can drop.
            dx, ds, dz = direction(sz)
            ap, ad = _max_step(s, ds, 1.0), _max_step(z, dz, 1.0)
            mu_aff = float((s + ap * ds) @ (z + ad * dz)) / m
            sigma = min(1.0, (mu_aff / mu) ** 3)
            # Not below a tenth of the tolerance: a barrier parameter far below it only
            # degrades the conditioning of the Newton system.
            mu_t = max(sigma * mu, min(mu, o.tol / 10))
            dx, ds, dz = direction(sz - mu_t + ds * dz)
            tau = max(o.tau_min, 1.0 - mu)
            ap, ad = _max_step(s, ds, tau), _max_step(z, dz, tau)
            # Filter conditions (Waechter & Biegler) against the current point only: a
            # trial point must reduce the infeasibility theta or the barrier objective
            # phi; close to feasibility a descent direction must give Armijo decrease.
            theta0 = float(np.abs(rp).sum())
            phi0 = f - mu_t * float(np.log(s).sum())
            dphi = float(gf @ dx) - mu_t * float((ds / s).sum())
            theta_max = 1e4 * max(1.0, theta0)
            f_type = dphi < 0 and theta0 <= 1e-4 * max(1.0, theta_max / 1e4)
            for _ in range(o.max_backtracks):
                xt = x + ap * dx
                st = s + ap * ds
                ft, gt = ev.fg(xt, p)
                if math.isfinite(ft + float(gt.sum())):
                    thetat = float(np.abs(cons(gt, xt) - st).sum())
                    phit = ft - mu_t * float(np.log(st).sum())
                    if thetat <= theta_max:
                        if f_type:
                            if phit <= phi0 + 1e-4 * ap * dphi:
                                break
                        elif thetat <= (1 - 1e-5) * theta0 or phit <= phi0 - 1e-5 * theta0:
                            break
                ap *= 0.5
            else:
                return self._stalled(x, f, g, it, c, f"line search failed (dual "
                                     f"{np.max(np.abs(rd)) / sd:.1e}, primal "
                                     f"{np.max(np.abs(rp)):.1e}, complementarity {mu:.1e})")
            x, s = xt, st
            z = z + ad * dz
            # Keep the multipliers within a band of the barrier's (Ipopt's kappa_sigma).
            np.minimum(np.maximum(z, mu_t / (1e10 * s), out=z), 1e10 * mu_t / s, out=z)
            f, g, gf, jg, h = ev.derivatives(x, p, net(z)[:ng])
            if not _finite(f, g, gf, jg, h):
                return IPMResult(x, f, g, it, False, "non-finite derivatives")
            c = cons(g, x)
        return self._stalled(x, f, g, o.max_iter, c, "iteration limit")

    def _solve_kernel(self, k: ipm_kernel.Kernel, native, x0: np.ndarray, p: np.ndarray,
                      ng: int, idx: np.ndarray, sign: np.ndarray, off: np.ndarray,
                      z0: np.ndarray, s0: np.ndarray | None, cons, net) -> IPMResult | None:
        """The iterations of :meth:`_solve` in the compiled kernel, on the compiled
        evaluations' entry points (``native``, :func:`.ipm_kernel.native`): the
        same steps, to rounding, from ``x0`` and the multipliers ``z0`` and slacks ``s0``
        of the inequalities ``sign * y[idx] + off >= 0`` (None: from the start's
        constraints). None where a compiled evaluation failed."""
        o, ev, D = self.opt, self.evals, ipm_kernel.D
        lay = self._layout(ng, idx, sign, x0.size)
        views, nums = lay.views, lay.nums
        lay.off[:] = off
        nums[:] = 0.0
        nums[:4] = o.tol, o.feas_tol, o.slack_tol, o.tau_min
        x, z, c = views["x"], views["z"], views["c"]
        x[:], z[:] = x0, z0
        out = ev.derivatives_raw(x, p, net(z)[:ng])  # where native's results point
        if not ev.compiled:  # that first evaluation failed: native's pointers are stale
            return None
        views["s"][:] = np.maximum(cons(out[1], x), o.mu_init) if s0 is None else s0
        p = np.ascontiguousarray(p, dtype=float)
        native.args[0][:3] = views["x_at"], p.ctypes.data, views["lam_at"]
        native.args[1][:2] = views["xt_at"], p.ctypes.data
        code = k.solve(lay.pointers, lay.numbers, native.table_at, o.max_iter,
                       o.max_backtracks)
        it, f, g = int(native.table[-1]), float(out[0][0]), out[1].copy()
        if code == ipm_kernel.EVALUATION:
            return None
        if code == ipm_kernel.NON_FINITE:
            why = "non-finite start" if it == 0 else "non-finite derivatives"
            return IPMResult(x.copy(), f, g, max(it - 1, 0), False, why)
        if code == ipm_kernel.CONVERGED:
            return IPMResult(x.copy(), f, g, it, True, "converged", net(z))
        if code == ipm_kernel.SINGULAR:
            return IPMResult(x.copy(), f, g, it, False, "singular Newton system")
        if code == ipm_kernel.LINE_SEARCH:
            sd = float(nums[D["sd"]])
            return self._stalled(
                x.copy(), f, g, it, c.copy(),
                f"line search failed (dual {nums[D['rdmax']] / sd:.1e}, primal "
                f"{nums[D['rpmax']]:.1e}, complementarity {nums[D['mu']]:.1e})")
        return self._stalled(x.copy(), f, g, o.max_iter, c.copy(), "iteration limit")

    def _layout(self, ng: int, idx: np.ndarray, sign: np.ndarray, nx: int) -> _Layout:
        """The kernel's workspace for inequalities ``idx`` (made once per set of finite
        bounds: a problem's solves mostly share one)."""
        key = (ng, nx, idx.tobytes(), sign.tobytes())
        lay = self._layouts.get(key)
        if lay is None:
            if len(self._layouts) >= 8:
                self._layouts.clear()
            lay = self._layouts[key] = _Layout.make(ng, nx, idx, sign, self._pattern)
        return lay

    @cached_property
    def _pattern(self):
        """The constraints' Jacobian pattern (:func:`.ipm_kernel.jacobian_pattern`): the
        evaluations' own, whatever the bounds."""
        return ipm_kernel.jacobian_pattern(self.evals.values_function)

    def _stalled(self, x, f, g, it: int, c: np.ndarray, why: str) -> IPMResult:
        """A failure where the method stopped making progress at ``x`` (constraints c)."""
        viol = max(0.0, -float(c.min()))
        return IPMResult(x, f, g, it, False, f"{why}, violation {viol:.1e}", None, False,
                         viol)

    @staticmethod
    def _factor(kkt: np.ndarray, last: float) -> tuple[np.ndarray | None, float]:
        """Cholesky factor (lower, LAPACK layout) of kkt + delta I, with the least delta
        found (Ipopt's rule: none first, then from a third of the last one, growing
        eightfold). LAPACK directly: numpy's wrappers cost more than the factorisation
        itself at this size, and numpy has no triangular solve."""
        chol, info = dpotrf(kkt, lower=1, clean=0)
        if info == 0:
            return chol, 0.0
        scale = max(1.0, float(np.max(np.abs(np.diag(kkt)))))
        delta = max(1e-8 * scale, last / 3.0) if last > 0 else 1e-4 * scale
        eye = np.eye(kkt.shape[0])
        for _ in range(30):
            chol, info = dpotrf(kkt + delta * eye, lower=1, clean=0)
            if info == 0:
                return chol, delta
            delta *= 8.0
        return None, delta
