/* The arithmetic of one iteration of the dense interior-point method (ipm.py), in C.

   ipm_solve runs a solve's iterations on the compiled evaluations, calling their C entry
   points, in one call instead of some sixty numpy calls per iteration, each of which
   costs more than its arithmetic at these sizes; the start (warm or cold) and the
   statuses stay in Python. The functions follow ipm.py's expressions operation by
   operation; sums run in numpy's pairwise order, dot and matrix products in plain order
   (not BLAS's), and the Newton matrix adds both bounds of a constraint in one weight, so
   results agree with the numpy path to rounding.

   A solve's state is a table of pointers and sizes P and a table of numbers D:
     P: m, nx, ng, idx, sign, off, x, s, z, xt, st, c, a, L, rd, rp, sz, sig, sigrp, dx,
        ds, dz, rc, tm, tn, lam, K, cols, rows, gptr, gcol, w, gv (the P_ names; a, with cols,
        the inequalities' Jacobian by rows, row k from rows[k] (m + 1 entries), over the
        structural nonzeros of dg/dx, row i at gcol[gptr[i]:gptr[i + 1]] (columns
        ascending, gv their values); L and K nx x nx row-major; lam ng + nx; tm, tn and w
        workspaces of m, nx and ng + nx)
     D: tol, feas_tol, slack_tol, tau_min, then the outputs (see the D_ names).
   An iteration is ipm_step, then ipm_measure on each trial point's values until it
   accepts one. */

#include <math.h>
#include <stdint.h>

enum { P_M, P_NX, P_NG, P_IDX, P_SIGN, P_OFF, P_X, P_S, P_Z, P_XT, P_ST, P_C, P_A, P_L,
       P_RD, P_RP, P_SZ, P_SIG, P_SIGRP, P_DX, P_DS, P_DZ, P_RC, P_TM, P_TN, P_LAM, P_K, P_COLS, P_ROWS, P_GPTR, P_GCOL, P_W, P_GV };
enum { D_TOL, D_FEAS, D_SLACK, D_TAU_MIN, D_MU, D_SD, D_RDMAX, D_RPMAX, D_MU_T, D_AP, D_AD,
       D_THETA0, D_PHI0, D_DPHI, D_DELTA, D_CMIN, D_THETA_MAX, D_FTYPE };

#define PTR(T, k) ((T *)(intptr_t)(P[k]))

/* numpy's pairwise sum of a contiguous float64 array (its reduction: the first element,
   then the pairwise sum of the rest). */
static double pairwise(const double *a, int64_t n)
{
    if (n < 8) {
        double res = 0.0;
        for (int64_t i = 0; i < n; i++) res += a[i];
        return res;
    }
    if (n <= 128) {
        double r[8];
        int64_t i;
        for (int j = 0; j < 8; j++) r[j] = a[j];
        for (i = 8; i < n - (n % 8); i += 8)
            for (int j = 0; j < 8; j++) r[j] += a[i + j];
        double res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]));
        for (; i < n; i++) res += a[i];
        return res;
    }
    int64_t n2 = n / 2;
    n2 -= n2 % 8;
    return pairwise(a, n2) + pairwise(a + n2, n - n2);
}

static double npsum(const double *a, int64_t n)
{
    return n == 0 ? 0.0 : a[0] + pairwise(a + 1, n - 1);
}

/* min of v over n entries as numpy's: NaN if any is NaN. */
static double npmin(const double *v, int64_t n)
{
    double w = v[0];
    for (int64_t k = 0; k < n; k++) {
        if (isnan(v[k])) return v[k];
        if (v[k] < w) w = v[k];
    }
    return w;
}

static double npmax(const double *v, int64_t n)
{
    double w = v[0];
    for (int64_t k = 0; k < n; k++) {
        if (isnan(v[k])) return v[k];
        if (v[k] > w) w = v[k];
    }
    return w;
}

static double py_min(double a, double b) { return b < a ? b : a; }
static double py_max(double a, double b) { return b > a ? b : a; }

/* c = sign * y[idx] + off with y = (g, x). */
static void cons(int64_t *P, const double *g, const double *x, double *c)
{
    int64_t m = P[P_M], ng = P[P_NG];
    const int64_t *idx = PTR(int64_t, P_IDX);
    const double *sign = PTR(double, P_SIGN), *off = PTR(double, P_OFF);
    for (int64_t k = 0; k < m; k++) {
        int64_t i = idx[k];
        double y = i < ng ? g[i] : x[i - ng];
        c[k] = sign[k] * y + off[k];
    }
}

/* Largest alpha in (0, 1] with v + alpha dv >= (1 - tau) v (v > 0); tm: workspace. */
static double max_step(int64_t m, const double *v, const double *dv, double tau, double *tm)
{
    for (int64_t k = 0; k < m; k++) tm[k] = dv[k] / v[k];
    double worst = npmin(tm, m);
    return worst >= -tau ? 1.0 : -tau / worst;
}

/* Cholesky factor L (row-major, lower) of K + delta I from K's lower triangle (K
   row-major); 0 on success. */
static int cholesky(int64_t n, const double *K, double delta, double *L)
{
    for (int64_t j = 0; j < n; j++) {
        double d = K[j * n + j] + delta;
        for (int64_t k = 0; k < j; k++) d -= L[j * n + k] * L[j * n + k];
        if (!(d > 0.0)) return 1;
        double ljj = sqrt(d);
        L[j * n + j] = ljj;
        for (int64_t i = j + 1; i < n; i++) {
            double v = K[i * n + j];
            for (int64_t k = 0; k < j; k++) v -= L[i * n + k] * L[j * n + k];
            L[i * n + j] = v / ljj;
        }
    }
    return 0;
}

/* Solve L L^T x = b in place. */
static void chol_solve(int64_t n, const double *L, double *b)
{
    for (int64_t i = 0; i < n; i++) {
        double v = b[i];
        for (int64_t k = 0; k < i; k++) v -= L[i * n + k] * b[k];
        b[i] = v / L[i * n + i];
    }
    for (int64_t i = n - 1; i >= 0; i--) {
        double v = b[i];
        for (int64_t k = i + 1; k < n; k++) v -= L[k * n + i] * b[k];
        b[i] = v / L[i * n + i];
    }
}

/* The Newton direction (dx, ds, dz) for the complementarity residual rc. */
static void direction(int64_t *P, const double *rc)
{
    int64_t m = P[P_M], nx = P[P_NX];
    const double *a = PTR(double, P_A), *s = PTR(double, P_S), *z = PTR(double, P_Z);
    const int64_t *cols = PTR(int64_t, P_COLS), *rows = PTR(int64_t, P_ROWS);
    const double *rd = PTR(double, P_RD), *sig = PTR(double, P_SIG);
    const double *sigrp = PTR(double, P_SIGRP), *L = PTR(double, P_L);
    double *dx = PTR(double, P_DX), *ds = PTR(double, P_DS), *dz = PTR(double, P_DZ);
    double *tm = PTR(double, P_TM);
    for (int64_t k = 0; k < m; k++) tm[k] = rc[k] / s[k];  /* rcs */
    for (int64_t j = 0; j < nx; j++) dx[j] = 0.0;
    for (int64_t k = 0; k < m; k++) {  /* a.T @ (sigrp + rcs) */
        double w = sigrp[k] + tm[k];
        for (int64_t e = rows[k]; e < rows[k + 1]; e++) dx[cols[e]] += a[e] * w;
    }
    for (int64_t j = 0; j < nx; j++) dx[j] = -rd[j] - dx[j];
    chol_solve(nx, L, dx);
    for (int64_t k = 0; k < m; k++) {
        double adx = 0.0;
        for (int64_t e = rows[k]; e < rows[k + 1]; e++) adx += a[e] * dx[cols[e]];
        dz[k] = -sigrp[k] - sig[k] * adx - tm[k];
        ds[k] = -(rc[k] + s[k] * dz[k]) / z[k];
    }
}

/* The trial point xt = x + ap dx, st = s + ap ds. */
static void trial(int64_t *P, double ap)
{
    int64_t m = P[P_M], nx = P[P_NX];
    const double *x = PTR(double, P_X), *s = PTR(double, P_S);
    const double *dx = PTR(double, P_DX), *ds = PTR(double, P_DS);
    double *xt = PTR(double, P_XT), *st = PTR(double, P_ST);
    for (int64_t j = 0; j < nx; j++) xt[j] = x[j] + ap * dx[j];
    for (int64_t k = 0; k < m; k++) st[k] = s[k] + ap * ds[k];
}

/* Whether f and every value of the n arrays are finite (their total is). */
static int finite_total(double f, const double *const *arr, const int64_t *len, int n)
{
    double t = f;
    for (int q = 0; q < n; q++) t += npsum(arr[q], len[q]);
    return isfinite(t);
}

/* One iteration up to the line search, at the point (x, s, z) with the values f, g and
   the derivatives gf, jg (column-major ng x nx) and h (column-major nx x nx).
   last: the iteration limit is reached (only the convergence test is made).
   Returns 4: non-finite values or derivatives; 1: converged; 2: the last iteration, not
   converged; 3: the Newton system stays singular; 0: a direction (dx, ds, dz) with its
   step lengths and line-search numbers in D, and the first trial point (xt, st). The
   constraints c are computed in every case but 4. */
static int ipm_step(int64_t *P, double *D, double f, const double *g, const double *gf,
             const double *jg, const double *h, int last)
{
    int64_t m = P[P_M], nx = P[P_NX], ng = P[P_NG];
    const int64_t *idx = PTR(int64_t, P_IDX);
    const double *sign = PTR(double, P_SIGN);
    const double *x = PTR(double, P_X), *s = PTR(double, P_S), *z = PTR(double, P_Z);
    double *c = PTR(double, P_C), *a = PTR(double, P_A), *L = PTR(double, P_L);
    double *rd = PTR(double, P_RD), *rp = PTR(double, P_RP), *sz = PTR(double, P_SZ);
    double *sig = PTR(double, P_SIG), *sigrp = PTR(double, P_SIGRP);
    double *ds = PTR(double, P_DS), *dz = PTR(double, P_DZ), *rc = PTR(double, P_RC);
    double *tm = PTR(double, P_TM), *tn = PTR(double, P_TN), *dx = PTR(double, P_DX);
    const double *arrs[4] = {g, gf, jg, h};
    int64_t lens[4] = {ng, nx, ng * nx, nx * nx};
    if (!finite_total(f, arrs, lens, 4)) return 4;
    cons(P, g, x, c);
    /* a = sign * dy/dx[idx] by rows: a constraint's structural nonzeros, a bound's one */
    int64_t *cols = PTR(int64_t, P_COLS), *rows = PTR(int64_t, P_ROWS);
    const int64_t *gptr = PTR(int64_t, P_GPTR), *gcol = PTR(int64_t, P_GCOL);
    double *gv = PTR(double, P_GV);
    for (int64_t i = 0; i < ng; i++)  /* dg/dx by rows: read once, then in order */
        for (int64_t q = gptr[i]; q < gptr[i + 1]; q++) gv[q] = jg[gcol[q] * ng + i];
    int64_t e = 0;
    for (int64_t k = 0; k < m; k++) {
        int64_t i = idx[k];
        rows[k] = e;
        if (i < ng) {
            for (int64_t q = gptr[i]; q < gptr[i + 1]; q++) {
                a[e] = sign[k] * gv[q];
                cols[e++] = gcol[q];
            }
        } else {
            a[e] = sign[k];
            cols[e++] = i - ng;
        }
    }
    rows[m] = e;
    for (int64_t j = 0; j < nx; j++) tn[j] = 0.0;
    for (int64_t k = 0; k < m; k++)  /* a.T @ z */
        for (int64_t q = rows[k]; q < rows[k + 1]; q++) tn[cols[q]] += a[q] * z[k];
    for (int64_t j = 0; j < nx; j++) rd[j] = gf[j] - tn[j];
    for (int64_t k = 0; k < m; k++) {
        rp[k] = c[k] - s[k];
        sz[k] = s[k] * z[k];
    }
    double mu = npsum(sz, m) / (double)m;
    double sd = py_max(1.0, npsum(z, m) / (100.0 * (double)m));
    for (int64_t j = 0; j < nx; j++) tn[j] = fabs(rd[j]);
    double rdmax = npmax(tn, nx);
    for (int64_t k = 0; k < m; k++) tm[k] = fabs(rp[k]);
    double rpmax = npmax(tm, m);
    D[D_MU] = mu;
    D[D_SD] = sd;
    D[D_RDMAX] = rdmax;
    D[D_RPMAX] = rpmax;
    D[D_CMIN] = npmin(c, m);
    if (rdmax <= D[D_TOL] * sd && -D[D_CMIN] <= D[D_FEAS] && rpmax <= D[D_SLACK]
            && npmax(sz, m) <= D[D_TOL] * sd)
        return 1;
    if (last) return 2;
    for (int64_t k = 0; k < m; k++) {
        sig[k] = z[k] / s[k];
        sigrp[k] = sig[k] * rp[k];
    }
    /* kkt = a.T @ (sig a) + h, its lower triangle: a row of a is +-dy_i/dx, so y_i
       weighs with the sum w_i of its inequalities' sig (both bounds in one pass) */
    double *K = PTR(double, P_K), *w = PTR(double, P_W);
    for (int64_t i = 0; i < ng + nx; i++) w[i] = 0.0;
    for (int64_t k = 0; k < m; k++) w[idx[k]] += sig[k];
    for (int64_t i = 0; i < nx; i++)
        for (int64_t j = 0; j <= i; j++) K[i * nx + j] = 0.0;
    for (int64_t i = 0; i < ng; i++) {
        double wi = w[i];
        if (wi == 0.0) continue;
        int64_t q0 = gptr[i], q1 = gptr[i + 1];
        for (int64_t r = q0; r < q1; r++) tn[r - q0] = wi * gv[r];
        for (int64_t q = q0; q < q1; q++) {
            double jq = gv[q], *Kq = K + gcol[q] * nx;
            for (int64_t r = q0; r <= q; r++)  /* columns ascending: gcol[r] <= gcol[q] */
                Kq[gcol[r]] += jq * tn[r - q0];
        }
    }
    for (int64_t j = 0; j < nx; j++) K[j * nx + j] += w[ng + j];
    for (int64_t i = 0; i < nx; i++)
        for (int64_t j = 0; j <= i; j++) K[i * nx + j] += h[j * nx + i];
    /* Ipopt's rule: no regularisation first, then from a third of the last one,
       growing eightfold */
    double last_delta = D[D_DELTA], delta = 0.0;
    if (cholesky(nx, K, 0.0, L)) {
        double scale = 1.0;
        for (int64_t i = 0; i < nx; i++) scale = py_max(scale, fabs(K[i * nx + i]));
        delta = last_delta > 0 ? py_max(1e-8 * scale, last_delta / 3.0) : 1e-4 * scale;
        int ok = 0;
        for (int t = 0; t < 30; t++) {
            if (!cholesky(nx, K, delta, L)) {
                ok = 1;
                break;
            }
            delta *= 8.0;
        }
        D[D_DELTA] = delta;
        if (!ok) return 3;
    }
    D[D_DELTA] = delta;
    /* Mehrotra: an affine step tells how far the barrier parameter can drop */
    direction(P, sz);
    double ap = max_step(m, s, ds, 1.0, tm), ad = max_step(m, z, dz, 1.0, tm);
    double mu_aff = 0.0;
    for (int64_t k = 0; k < m; k++) mu_aff += (s[k] + ap * ds[k]) * (z[k] + ad * dz[k]);
    mu_aff /= (double)m;
    double sigma = py_min(1.0, pow(mu_aff / mu, 3.0));
    double mu_t = py_max(sigma * mu, py_min(mu, D[D_TOL] / 10.0));
    for (int64_t k = 0; k < m; k++) rc[k] = (sz[k] - mu_t) + ds[k] * dz[k];
    direction(P, rc);
    double tau = py_max(D[D_TAU_MIN], 1.0 - mu);
    ap = max_step(m, s, ds, tau, tm);
    ad = max_step(m, z, dz, tau, tm);
    for (int64_t k = 0; k < m; k++) tm[k] = fabs(rp[k]);
    double theta0 = npsum(tm, m);
    for (int64_t k = 0; k < m; k++) tm[k] = log(s[k]);
    double phi0 = f - mu_t * npsum(tm, m);
    double gdx = 0.0;
    for (int64_t j = 0; j < nx; j++) gdx += gf[j] * dx[j];
    for (int64_t k = 0; k < m; k++) tm[k] = ds[k] / s[k];
    D[D_DPHI] = gdx - mu_t * npsum(tm, m);
    D[D_MU_T] = mu_t;
    D[D_AP] = ap;
    D[D_AD] = ad;
    D[D_THETA0] = theta0;
    D[D_PHI0] = phi0;
    /* Filter conditions (Waechter & Biegler) against the current point only */
    D[D_THETA_MAX] = 1e4 * py_max(1.0, theta0);
    D[D_FTYPE] = D[D_DPHI] < 0 && theta0 <= 1e-4 * py_max(1.0, D[D_THETA_MAX] / 1e4);
    trial(P, ap);
    return 0;
}

/* Accept the trial point: x, s = xt, st; z + ad dz kept within a band of the barrier's
   (Ipopt's kappa_sigma); lam = the multipliers of y = (g, x), CasADi's signs. */
static void accept(int64_t *P, const double *D)
{
    int64_t m = P[P_M], nx = P[P_NX], ng = P[P_NG];
    const int64_t *idx = PTR(int64_t, P_IDX);
    const double *sign = PTR(double, P_SIGN), *dz = PTR(double, P_DZ);
    double *x = PTR(double, P_X), *s = PTR(double, P_S), *z = PTR(double, P_Z);
    const double *xt = PTR(double, P_XT), *st = PTR(double, P_ST);
    double *lam = PTR(double, P_LAM);
    double ad = D[D_AD], mu_t = D[D_MU_T];
    for (int64_t j = 0; j < nx; j++) x[j] = xt[j];
    for (int64_t k = 0; k < m; k++) {
        s[k] = st[k];
        double v = z[k] + ad * dz[k];
        double lo = mu_t / (1e10 * s[k]), hi = 1e10 * mu_t / s[k];
        v = (isnan(v) || isnan(lo)) ? NAN : (v > lo ? v : lo);  /* np.maximum */
        v = (isnan(v) || isnan(hi)) ? NAN : (v < hi ? v : hi);  /* np.minimum */
        z[k] = v;
    }
    for (int64_t i = 0; i < ng + nx; i++) lam[i] = 0.0;
    for (int64_t k = 0; k < m; k++) lam[idx[k]] += sign[k] * z[k];
    for (int64_t i = 0; i < ng + nx; i++) lam[i] = -lam[i];
}

/* The line search's test of the trial point (xt, st) with values ft, gt: a trial point
   must reduce the infeasibility theta or the barrier objective phi; close to
   feasibility a descent direction must give Armijo decrease. Returns 1 and moves to it
   (x, s, z, lam) if it passes, else 0 and the next trial point (half the step). */
static int ipm_measure(int64_t *P, double *D, double ft, const double *gt)
{
    int64_t m = P[P_M], ng = P[P_NG];
    double ap = D[D_AP];
    if (isfinite(ft + npsum(gt, ng))) {
        const double *xt = PTR(double, P_XT), *st = PTR(double, P_ST);
        double *tm = PTR(double, P_TM);
        cons(P, gt, xt, tm);
        for (int64_t k = 0; k < m; k++) tm[k] = fabs(tm[k] - st[k]);
        double thetat = npsum(tm, m);
        for (int64_t k = 0; k < m; k++) tm[k] = log(st[k]);
        double phit = ft - D[D_MU_T] * npsum(tm, m);
        double theta0 = D[D_THETA0], phi0 = D[D_PHI0];
        if (thetat <= D[D_THETA_MAX]) {
            int ok = D[D_FTYPE] != 0.0
                ? phit <= phi0 + 1e-4 * ap * D[D_DPHI]
                : (thetat <= (1 - 1e-5) * theta0 || phit <= phi0 - 1e-5 * theta0);
            if (ok) {
                accept(P, D);
                return 1;
            }
        }
    }
    D[D_AP] = ap * 0.5;
    trial(P, D[D_AP]);
    return 0;
}

/* A CasADi-generated function (codegen's signature, casadi_int = int64_t). */
typedef int (*casadi_fn)(const double **arg, double **res, int64_t *iw, double *w, int mem);

enum { E_ALL, E_ALL_ARG, E_ALL_RES, E_ALL_IW, E_ALL_W, E_FG, E_FG_ARG, E_FG_RES, E_FG_IW,
       E_FG_W, E_ITER };

/* The whole iteration loop on the compiled evaluations E (the values and derivatives
   function "all" and the values function "fg", their argument and result pointer tables
   and work arrays: all's arguments x, p, lam and results f, g, grad f, dg/dx, H; fg's
   arguments xt, p and results f, g), from the derivatives already evaluated at x.
   Returns ipm_step's outcomes 1 (converged), 2 (iteration limit), 3 (singular) or 4
   (non-finite values), 5: the line search failed, 6: an evaluation failed; the
   iteration it ended in goes to E[E_ITER]. */
int ipm_solve(int64_t *P, double *D, int64_t *E, int64_t max_iter, int64_t max_backtracks)
{
    casadi_fn all = (casadi_fn)(intptr_t)E[E_ALL], fg = (casadi_fn)(intptr_t)E[E_FG];
    const double **all_arg = (const double **)(intptr_t)E[E_ALL_ARG];
    double **all_res = (double **)(intptr_t)E[E_ALL_RES];
    const double **fg_arg = (const double **)(intptr_t)E[E_FG_ARG];
    double **fg_res = (double **)(intptr_t)E[E_FG_RES];
    int64_t *all_iw = (int64_t *)(intptr_t)E[E_ALL_IW], *fg_iw = (int64_t *)(intptr_t)E[E_FG_IW];
    double *all_w = (double *)(intptr_t)E[E_ALL_W], *fg_w = (double *)(intptr_t)E[E_FG_W];
    for (int64_t it = 0; it <= max_iter; it++) {
        E[E_ITER] = it;
        int code = ipm_step(P, D, all_res[0][0], all_res[1], all_res[2], all_res[3],
                            all_res[4], it == max_iter);
        if (code) return code;
        int accepted = 0;
        for (int64_t b = 0; b < max_backtracks && !accepted; b++) {
            if (fg(fg_arg, fg_res, fg_iw, fg_w, 0)) return 6;
            accepted = ipm_measure(P, D, fg_res[0][0], fg_res[1]);
        }
        if (!accepted) return 5;
        if (all(all_arg, all_res, all_iw, all_w, 0)) return 6;
    }
    return 2;
}
