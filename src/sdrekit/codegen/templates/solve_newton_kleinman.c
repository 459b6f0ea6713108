/* requires: newton gj lyap_c */
/* ==== SDRE at a frozen state: Newton-Kleinman on the CARE ====================================
 *   CARE:  Res(P) = A'P + P A - P G P + Q = 0,  G = B R^-1 B',  K = R^-1 B'P,  u = -K x
 *   The rules of sdrekit._jit.algorithm, as the compiled Python step follows them:
 *   correction form  Ac' N + N Ac = -Res(P), Ac = A - G P, P <- P + N  (Lyapunov, lyapunov_c);
 *   stop when the relative residual is <= NEWTON_TOL, or <= NEWTON_ACCEPT once the relative
 *   correction was <= NEWTON_STEP (rounding level); NEWTON_MAX_ITER corrections per start.
 *   Certificate (Q >= 0): P > 0 and -(Ac'P + P Ac) > 0 (Cholesky with CHOLESKY_MARGIN), or the
 *   solution Y of Ac'Y + Y Ac = -I is > 0: then A - B K is Hurwitz (Lyapunov's theorem).
 *   Starts: 3 P - 3 Pp + Ppp or 2 P - Pp (the last solutions extrapolated), P (the last
 *   solution), then the matrix sign function of
 *   the Hamiltonian (flag COLD_START); for N = 2, M = 1 the closed form comes first. */

/* K = R^-1 B' P */
static void gain_care(const real b[N * M], const real p[N * N], real k[M * N])
{
    real btp[M * N];
    mat_mul_tn(b, p, btp, N, M, N);
    mat_mul(R_INV, btp, k, M, M, N);
}

/* The relative CARE residual at x; leaves A'X, G X, X G X in s->atx, s->gx, s->xgx. */
static real care_residual(@P@_t *s, const real q[N * N], const real x[N * N])
{
    int i, j;
    real r = 0, scale;
    mat_mul_tn(s->a, x, s->atx, N, N, N);
    mat_mul(s->g, x, s->gx, N, N, N);
    mat_mul(x, s->gx, s->xgx, N, N, N);
    for (i = 0; i < N; ++i) {
        for (j = 0; j < N; ++j) {
            const real v = s->atx[i * N + j] + s->atx[j * N + i] - s->xgx[i * N + j] + q[i * N + j];
            r += v * v;
        }
    }
    scale = fro(q, N * N) + 2 * fro(s->atx, N * N) + fro(s->xgx, N * N);
    return R_SQRT(r) / (scale > R_MIN ? scale : R_MIN);
}

/* 1 when A - G x is certified Hurwitz (after care_residual at x). */
static int care_certified(@P@_t *s, const real x[N * N])
{
    int i, j;
    for (i = 0; i < N; ++i) {
        for (j = 0; j < N; ++j) {
            s->w[i * N + j] = 2 * s->xgx[i * N + j] - s->atx[i * N + j] - s->atx[j * N + i];
        }
    }
    if (positive_definite(x, s->chk) && positive_definite(s->w, s->chk)) {
        return 1;
    }
    for (i = 0; i < N * N; ++i) {
        s->ac[i] = s->a[i] - s->gx[i];
        s->w[i] = (i % (N + 1) == 0) ? 1 : 0;
    }
    if (!lyapunov_c(s->ac, s->w, s->nk, s->sys, s->rhs)) {
        return 0;
    }
    return positive_definite(s->nk, s->chk);
}

/* Newton-Kleinman from x (overwritten with the last iterate). Returns a @PU@_SOLVE_ status:
 * WARM (converged and certified) or negative; on NO_CONVERGENCE a certified last iterate is
 * kept in s->xc (*candidate = 1). Adds its Lyapunov solves to s->iterations. */
static int newton_kleinman(@P@_t *s, const real q[N * N], real x[N * N], int *candidate)
{
    int i, j, it;
    real res = care_residual(s, q, x), step = R_MAX, size;
    for (it = 0; it <= NEWTON_MAX_ITER; ++it) {   /* it: corrections done */
        if (res <= NEWTON_TOL || (step <= NEWTON_STEP && res <= NEWTON_ACCEPT)) {
            return care_certified(s, x) ? @PU@_SOLVE_WARM : @PU@_SOLVE_NO_CERTIFICATE;
        }
        if (it == NEWTON_MAX_ITER || !(res <= R_MAX)) {
            break;
        }
        /* w = Q + X0 G X0 > 0 but X1 not > 0: the start does not stabilize */
        if (it == 1 && positive_definite(s->w, s->chk) && !positive_definite(x, s->chk)) {
            return @PU@_SOLVE_NOT_STABILIZING;
        }
        for (i = 0; i < N; ++i) {
            for (j = 0; j < N; ++j) {
                s->ac[i * N + j] = s->a[i * N + j] - s->gx[i * N + j];
                s->w[i * N + j] = s->atx[i * N + j] + s->atx[j * N + i] - s->xgx[i * N + j]
                                  + q[i * N + j];
            }
        }
        symmetrize(s->w);
        if (!lyapunov_c(s->ac, s->w, s->nk, s->sys, s->rhs)) {
            return @PU@_SOLVE_SINGULAR;
        }
        for (i = 0; i < N * N; ++i) {
            x[i] += s->nk[i];
        }
        ++s->iterations;
        if (it == 0) {   /* tested before a second correction */
            for (i = 0; i < N * N; ++i) {
                s->w[i] = q[i] + s->xgx[i];
            }
        }
        size = fro(x, N * N);
        step = fro(s->nk, N * N) / (size > R_MIN ? size : R_MIN);
        res = care_residual(s, q, x);
    }
    if (res <= R_MAX && care_certified(s, x)) {   /* the budget ran out: keep a candidate */
        copy(s->xc, x, N * N);
        *candidate = 1;
    }
    return @PU@_SOLVE_NO_CONVERGENCE;
}

/* 1 when every entry is finite */
static int all_finite(const real *a, int count)
{
    int i;
    for (i = 0; i < count; ++i) {
        if (!(a[i] - a[i] == 0)) {
            return 0;
        }
    }
    return 1;
}

#define N2 (2 * N)
/* The direct start: X from the matrix sign of H = [[A, -G], [-Q, -A']] (Roberts 1971; Newton
 * iteration with Frobenius-norm scaling, Higham 1986), sign(H) [I; X] = -[I; X] solved in least
 * squares. Returns 0 when it breaks down (Hamiltonian eigenvalues on or near the axis).
 * Cost per iteration: one 2N x 2N inverse, (2N)^3 multiply-adds; at most SIGN_MAXITER. */
static int sign_care(@P@_t *s, const real q[N * N], real x[N * N])
{
    real *z = s->hz, *zi = s->hzi, *zw = s->hzw, det;
    int i, j, l, it, scaling = 1, converged = 0;
    for (i = 0; i < N; ++i) {
        for (j = 0; j < N; ++j) {
            z[i * N2 + j] = s->a[i * N + j];
            z[i * N2 + N + j] = -s->g[i * N + j];
            z[(N + i) * N2 + j] = -q[i * N + j];
            z[(N + i) * N2 + N + j] = -s->a[j * N + i];
        }
    }
    for (it = 0; it < SIGN_MAXITER && !converged; ++it) {
        real c, diff = 0, size = 0;
        copy(zw, z, N2 * N2);
        if (!gj_inverse(zw, zi, N2, &det)) {
            return 0;
        }
        c = scaling ? R_SQRT(fro(zi, N2 * N2) / fro(z, N2 * N2)) : 1;   /* norm scaling */
        for (i = 0; i < N2 * N2; ++i) {
            const real v = (real)0.5 * (c * z[i] + zi[i] / c);
            const real d = v - z[i];
            diff += d * d;
            size += v * v;
            z[i] = v;
        }
        if (!(size <= R_MAX)) {
            return 0;
        }
        if (diff <= SIGN_UNSCALE * SIGN_UNSCALE * size) {
            scaling = 0;
        }
        if (diff <= SIGN_TOL * SIGN_TOL * size) {
            converged = 1;
        }
    }
    if (!converged) {
        return 0;
    }
    /* [W12; W22 + I] X = -[W11 + I; W21]:  (M'M) X = M'(-[W11 + I; W21]) */
    for (i = 0; i < N; ++i) {
        for (j = 0; j < N; ++j) {
            real mm = 0, mn = 0;
            for (l = 0; l < N; ++l) {
                const real w12i = z[l * N2 + N + i], w12j = z[l * N2 + N + j];
                const real w22i = z[(N + l) * N2 + N + i] + (l == i ? 1 : 0);
                const real w22j = z[(N + l) * N2 + N + j] + (l == j ? 1 : 0);
                const real w11j = z[l * N2 + j] + (l == j ? 1 : 0);
                const real w21j = z[(N + l) * N2 + j];
                mm += w12i * w12j + w22i * w22j;
                mn -= w12i * w11j + w22i * w21j;
            }
            s->ls1[i * N + j] = mm;
            s->ls2[i * N + j] = mn;
        }
    }
    if (!gj_inverse(s->ls1, s->nk, N, &det)) {
        return 0;
    }
    mat_mul(s->nk, s->ls2, x, N, N, N);
    symmetrize(x);
    return all_finite(x, N * N);
}
#undef N2

/* The SDRE at x: the starts of the header comment in order. On success s->P, s->Pp, s->Ppp and
 * s->K take the new solution, the previous ones and the gain; on failure they are left as they
 * were.
 * s->solve receives the @PU@_SOLVE_ status. */
static int sdre_solve(@P@_t *s, const real x[N])
{
    int attempt, candidate = 0, flags = 0, status = @PU@_SOLVE_NOT_STABILIZING;
@Q_SETUP@
    input_weight(s->b, s->g);
    s->iterations = 0;
@CLOSED_FORM_CALL@
    for (attempt = 0; status < 0 && attempt < 3; ++attempt) {
        if (attempt < 2) {
            if (!warm_start(attempt, s->warm, s->P, s->Pp, s->Ppp, s->xw)) {
                continue;
            }
        } else {
            flags |= @PU@_COLD_START;
            if (!sign_care(s, q, s->xw)) {
                status = @PU@_SOLVE_DIRECT_FAILED;
                break;
            }
        }
        status = newton_kleinman(s, q, s->xw, &candidate);
        if (status == @PU@_SOLVE_WARM && attempt == 2) {
            status = @PU@_SOLVE_DIRECT;
        }
    }
    s->solve = status;
    if (status < 0) {
        if (!candidate) {
            ++s->failures;
            return flags | @PU@_FAILED;
        }
        flags |= @PU@_NOT_CONVERGED;   /* the last certified iterate */
        copy(s->xw, s->xc, N * N);
    }
    s->warm = keep_solution(s->P, s->Pp, s->Ppp, s->xw, s->warm, status == @PU@_SOLVE_WARM);
    gain_care(s->b, s->P, s->K);
    return flags;
}
