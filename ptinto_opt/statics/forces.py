"""The feet's ground forces of PTINTO.md section 8: the smallest sum of |f_j|^2 that holds
the robot in static equilibrium with f_z >= 0 inside the friction pyramid.

All states are solved at once in closed form, the minimum-norm solution of the six
equilibrium equations alone: with moments about the supported feet's centroid G the
normal matrix is block diagonal, so f_j = (0, 0, W / k) + lam x e_j (e_j = F_j - G,
J lam = (C - G) x (0, 0, W), J = sum |e_j|^2 I - e_j e_j^T). Where no inequality is active
that is the QP's optimum; the other states go to OSQP, one problem per support pattern,
set up once and updated (its matrix) and warm-started from state to state.
"""

from __future__ import annotations

import numpy as np

from ptinto_opt.statics.loads import Loads

# A state's closed form needs the QP when an inequality is violated by more than this
# fraction of the weight (1e-12: round-off only), or when the feet are (nearly) collinear.
_ACTIVE_TOL = 1e-12
_SINGULAR = 1e-9  # det J / (trace J / 3)^3 below this: collinear feet
_CHECK_TOL = 1e-6  # [fraction of W] what an OSQP answer may miss an inequality by


def closed_form(feet: np.ndarray, supp: np.ndarray, com: np.ndarray, weight: float
                ) -> tuple[np.ndarray, np.ndarray]:
    """The minimum-norm equilibrium forces of every state, (n, 6, 3) [N], and whether each
    must go to the QP whatever its inequalities: fewer than three feet, or collinear ones.

    Written out in components (J symmetric, solved by its adjugate): a few dozen numpy
    operations for any number of states.
    """
    w = supp.astype(float)
    k = w.sum(axis=1)
    kk = np.maximum(k, 1.0)
    centroid = (w[..., None] * feet).sum(axis=1) / kk[:, None]  # G, (n, 3)
    ex, ey, ez = ((feet[..., c] - centroid[:, c, None]) * w for c in range(3))
    sxx, syy, szz = (ex * ex).sum(1), (ey * ey).sum(1), (ez * ez).sum(1)
    sxy, sxz, syz = (ex * ey).sum(1), (ex * ez).sum(1), (ey * ez).sum(1)
    trace = sxx + syy + szz
    a, d, f = trace - sxx, trace - syy, trace - szz  # J = [[a, b, c], [b, d, e], [c, e, f]]
    b, c, e_ = -sxy, -sxz, -syz
    c00, c01, c02 = d * f - e_ * e_, c * e_ - b * f, b * e_ - c * d
    c11, c12 = a * f - c * c, b * c - a * e_
    det = a * c00 + b * c01 + c * c02
    scale = np.maximum(trace / 3.0, 1e-30)
    singular = ~(det / scale ** 3 >= _SINGULAR)
    det = np.where(singular, 1.0, det)
    # tau = (C - G) x (0, 0, W): (W dy, -W dx, 0), G the feet's centroid.
    tx = weight * (com[:, 1] - centroid[:, 1]) / det
    ty = -weight * (com[:, 0] - centroid[:, 0]) / det
    lx, ly, lz = ((c00 * tx + c01 * ty)[:, None], (c01 * tx + c11 * ty)[:, None],
                  (c02 * tx + c12 * ty)[:, None])
    out = np.empty(feet.shape)
    out[..., 0] = ly * ez - lz * ey
    out[..., 1] = lz * ex - lx * ez
    out[..., 2] = lx * ey - ly * ex + (weight / kk)[:, None] * w
    return out, singular | (k < 3)


def violation(forces: np.ndarray, mu: float) -> np.ndarray:
    """How far each foot's force is outside f_z >= 0 and the friction pyramid, (n, 6) [N]."""
    fz = forces[..., 2]
    return np.maximum.reduce([-fz, np.abs(forces[..., 0]) - mu * fz,
                              np.abs(forces[..., 1]) - mu * fz])


class ForceSolver:
    """The forces of states given in chunks (:meth:`solve`), with the OSQP problems of the
    support patterns met so far kept for the next chunk. ``qp_states`` counts the states
    that needed OSQP; ``failures`` those without equilibrium, ``failure`` names the first
    (a row, pace and section, and why)."""

    def __init__(self, loads: Loads):
        self.loads = loads
        self.qp_states = self.failures = 0
        self.failure: str | None = None
        self._qps: dict[int, _PatternQP] = {}

    def solve(self, feet: np.ndarray, supp: np.ndarray, com: np.ndarray,
              where=None) -> np.ndarray:
        """Forces of every state (n, 6, 3) [N] from the world feet (n, 6, 3), supports
        (n, 6) and world centres of mass (n, 3). A state without equilibrium gets the
        least-squares forces of the equilibrium equations (which break them or an
        inequality, for the checker to see) and is counted in ``failures``, named by
        ``where(i)`` in ``failure``."""
        weight = self.loads.weight
        f, need = closed_form(feet, supp, com, weight)
        need |= (violation(f, self.loads.mu) > _ACTIVE_TOL * weight).any(axis=1)
        for i in np.flatnonzero(need):
            on = supp[i]
            code = int(on @ (1 << np.arange(6)))
            qp = self._qps.get(code)
            if qp is None and on.any():
                qp = self._qps[code] = _PatternQP(on, self.loads.mu)
            x = None if qp is None else qp.solve(feet[i, on] - com[i])
            self.qp_states += 1
            if x is None:
                x = _least_squares(feet[i, on] - com[i])
                if self.failures == 0:
                    at = f"state {i}" if where is None else where(int(i))
                    self.failure = (f"{at}: no static equilibrium: {_why(feet[i], on, com[i])}"
                                    f" (mu = {self.loads.mu:g})")
                self.failures += 1
            f[i] = 0.0
            f[i, on] = weight * x.reshape(-1, 3)
        return f


def _equilibrium_rows(r: np.ndarray, extra: int = 0) -> np.ndarray:
    """The six equilibrium rows (force sum, then moments r_j x x_j) of x (3k,) for the
    feet at ``r`` (k, 3) from the centre of mass, over ``extra`` zero rows."""
    a = np.zeros((6 + extra, 3 * len(r)))
    for j, (x, y, z) in enumerate(r):
        a[0:3, 3 * j:3 * j + 3] = np.eye(3)
        a[3:6, 3 * j:3 * j + 3] = [[0, -z, y], [z, 0, -x], [-y, x, 0]]  # r x (.)
    return a


def _least_squares(r: np.ndarray) -> np.ndarray:
    """The least-squares, minimum-norm x (3k,) of the equilibrium equations in units of
    the weight, for the feet at ``r`` (k, 3) from the centre of mass."""
    return np.linalg.lstsq(_equilibrium_rows(r), np.array([0.0, 0.0, 1.0, 0.0, 0.0, 0.0]),
                           rcond=None)[0]


def _why(feet: np.ndarray, supp: np.ndarray, com: np.ndarray) -> str:
    from ptinto_opt.statics.margins import support_margin

    margin = support_margin(com[:2], feet[supp, :2])
    legs = ",".join(str(j + 1) for j in np.flatnonzero(supp))
    if not np.isfinite(margin):
        return f"feet {legs} span no support polygon"
    side = "outside" if margin < 0 else "inside"
    return (f"the centre of mass is {100 * abs(margin):.1f} cm {side} the support polygon "
            f"of feet {legs}")


class _PatternQP:
    """OSQP's problem for one support pattern of k feet, in units of the weight W:
    minimise |x|^2 subject to sum x_j = (0, 0, 1), sum r_j x x_j = 0 (r_j = F_j - C) and
    |x_jx|, |x_jy| <= mu x_jz (which implies x_jz >= 0). Only the moment rows change from
    state to state: they are updated in place and each solve starts from the last."""

    def __init__(self, supp: np.ndarray, mu: float):
        import osqp  # deferred: only states with an active inequality need it
        import scipy.sparse as sp

        self.k = k = int(supp.sum())
        self.mu = mu
        a = self._matrix(np.ones((k, 3)))
        self._mask = a != 0.0  # the structure: every entry any r can make nonzero
        lo = np.concatenate([[0, 0, 1, 0, 0, 0], np.full(4 * k, -np.inf)])
        hi = np.concatenate([[0, 0, 1, 0, 0, 0], np.zeros(4 * k)])
        self._b = lo[:6]
        self.osqp = osqp.OSQP()
        self.osqp.setup(sp.eye(3 * k, format="csc"), np.zeros(3 * k),
                        sp.csc_matrix(a * self._mask), lo, hi, verbose=False, polishing=True,
                        eps_abs=1e-9, eps_rel=1e-9, max_iter=20000, warm_starting=True)

    def _matrix(self, r: np.ndarray) -> np.ndarray:
        k, mu = self.k, self.mu
        a = _equilibrium_rows(r, 4 * k)
        for j in range(k):
            a[6 + 4 * j:10 + 4 * j, 3 * j:3 * j + 3] = [[1, 0, -mu], [-1, 0, -mu],
                                                         [0, 1, -mu], [0, -1, -mu]]
        return a

    def solve(self, r: np.ndarray) -> np.ndarray | None:
        """x (3k,) for the feet at ``r`` from the centre of mass, (k, 3) [m]; None when
        there is none."""
        import osqp

        a = self._matrix(r)
        self.osqp.update(Ax=a.T[self._mask.T])
        res = self.osqp.solve(raise_error=False)
        status = res.info.status_val
        if status not in (osqp.SolverStatus.OSQP_SOLVED,
                          osqp.SolverStatus.OSQP_SOLVED_INACCURATE):
            return None
        x = np.asarray(res.x, dtype=float)
        # Onto the equalities exactly (the smallest change), then verify the inequalities.
        eq = a[:6]
        x = x - eq.T @ np.linalg.solve(eq @ eq.T, eq @ x - self._b)
        if (a[6:] @ x).max() > _CHECK_TOL:
            return None
        return x
