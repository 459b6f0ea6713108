/* requires: newton gj lyap_d lyap_rhs care_parts dare_parts */
/* ==== SDRE at a frozen state: Hewer's method on the DARE =====================================
 *   Model: Ad = I + DT A(x), Bd = DT B(x)  (Euler, thesis (4.18)-(4.19))
 *   DARE:  Res(P) = Ad'P Ad - P - Ad'P Bd (R + Bd'P Bd)^-1 Bd'P Ad + Q = 0,
 *          K = (R + Bd'P Bd)^-1 Bd'P Ad
 *   The rules of sdrekit._jit.algorithm, as the compiled Python step follows them:
 *   correction form  Ac' N Ac - N = -Res(P), Ac = Ad - Bd K(P), P <- P + N  (Stein, lyapunov_d);
 *   stop when the relative residual is <= NEWTON_TOL, or <= NEWTON_ACCEPT once the relative
 *   correction was <= NEWTON_STEP (rounding level); NEWTON_MAX_ITER corrections per start.
 *   Forward-error test: cond = step / max(res, EPS) from the last correction; accept only after
 *   one correction with cond max(res, EPS) <= FORWARD, give up when cond EPS > FORWARD (the
 *   residual's rounding alone is above it: NO_CONVERGENCE, the certified iterate is kept).
 *   Certificate (Q >= 0): P > 0 and P - Ac'P Ac > 0 (Cholesky with CHOLESKY_MARGIN), or the
 *   solution Y of Ac'Y Ac - Y = -I is > 0: then Ad - Bd K is Schur stable.
 *   Starts: 3 P - 3 Pp + Ppp or 2 P - Pp (the last solutions extrapolated), P (the last
 *   solution), then structure-preserving doubling
 *   (flag COLD_START). */

/* K(x) into s->kw, Ad'X Ad into s->atx and quad = (Bd'X Ad)' K into s->xgx; returns the
 * relative DARE residual, or -1 when R + Bd'X Bd is not positive definite. */
static real dare_terms(@P@_t *s, const real q[N * N], const real x[N * N])
{
    int i;
    real r = 0, scale;
    if (!gain_dare(s, s->a, s->b, x, s->kw)) {
        return -1;
    }
    mat_mul(x, s->a, s->gx, N, N, N);
    mat_mul_tn(s->a, s->gx, s->atx, N, N, N);
    mat_mul_tn(s->btpa, s->kw, s->xgx, M, N, N);
    for (i = 0; i < N * N; ++i) {
        const real v = s->atx[i] - x[i] - s->xgx[i] + q[i];
        r += v * v;
    }
    scale = fro(q, N * N) + fro(s->atx, N * N) + fro(x, N * N) + fro(s->xgx, N * N);
    return R_SQRT(r) / (scale > R_MIN ? scale : R_MIN);
}

/* 1 when s->ac = Ad - Bd K(x) is certified Schur stable. */
static int dare_certified(@P@_t *s, const real x[N * N])
{
    int i;
    mat_mul(x, s->ac, s->gx, N, N, N);
    mat_mul_tn(s->ac, s->gx, s->w, N, N, N);
    for (i = 0; i < N * N; ++i) {
        s->w[i] = x[i] - s->w[i];
    }
    symmetrize(s->w);
    if (positive_definite(x, s->chk) && positive_definite(s->w, s->chk)) {
        return 1;
    }
    for (i = 0; i < N * N; ++i) {
        s->w[i] = (i % (N + 1) == 0) ? 1 : 0;
    }
    if (!lyapunov_d(s->ac, s->w, s->nk, s->sys, s->rhs)) {
        return 0;
    }
    return positive_definite(s->nk, s->chk);
}

/* Hewer from x (overwritten); status and s->xc / *candidate as newton_kleinman's. */
static int hewer(@P@_t *s, const real q[N * N], real x[N * N], int *candidate)
{
    int i, it;
    real res = R_MAX, step = R_MAX, cond = R_MAX, size;
    for (it = 0; it <= NEWTON_MAX_ITER; ++it) {   /* it: corrections done */
        res = dare_terms(s, q, x);
        if (res < 0) {
            return @PU@_SOLVE_R_NOT_PD;
        }
        closed_loop(s->a, s->b, s->kw, s->ac);
        if (!(res <= R_MAX)) {
            break;
        }
        if ((res <= NEWTON_TOL || (step <= NEWTON_STEP && res <= NEWTON_ACCEPT))
            && it > 0 && cond * (res > EPS ? res : EPS) <= FORWARD) {
            return dare_certified(s, x) ? @PU@_SOLVE_WARM : @PU@_SOLVE_NO_CERTIFICATE;
        }
        if (it == NEWTON_MAX_ITER || (it > 0 && cond * EPS > FORWARD)) {
            break;
        }
        /* w = Q + K0'R K0 > 0 but X1 not > 0: the start does not stabilize */
        if (it == 1 && positive_definite(s->w, s->chk) && !positive_definite(x, s->chk)) {
            return @PU@_SOLVE_NOT_STABILIZING;
        }
        for (i = 0; i < N * N; ++i) {
            s->w[i] = s->atx[i] - x[i] - s->xgx[i] + q[i];
        }
        symmetrize(s->w);
        if (!lyapunov_d(s->ac, s->w, s->nk, s->sys, s->rhs)) {
            return @PU@_SOLVE_SINGULAR;
        }
        for (i = 0; i < N * N; ++i) {
            x[i] += s->nk[i];
        }
        ++s->iterations;
        if (it == 0) {   /* tested before a second correction */
            lyapunov_rhs(q, s->kw, s->w);
        }
        size = fro(x, N * N);
        step = fro(s->nk, N * N) / (size > R_MIN ? size : R_MIN);
        cond = step / (res > EPS ? res : EPS);
    }
    if (res <= R_MAX && dare_certified(s, x)) {   /* the budget ran out: keep a candidate */
        copy(s->xc, x, N * N);
        *candidate = 1;
    }
    return @PU@_SOLVE_NO_CONVERGENCE;
}

/* The direct start: structure-preserving doubling (Chu, Fan, Lin 2005), G = Bd R^-1 Bd':
 * A <- A (I + G H)^-1 A, G <- G + A (I + G H)^-1 G A', H <- H + A' H (I + G H)^-1 A, H -> X.
 * Returns 0 on breakdown or no convergence (SDA_TOL, at most SDA_MAXITER). */
static int sda_dare(@P@_t *s, const real q[N * N], real x[N * N])
{
    real *ak = s->sda, *gk = ak + N * N, *wm = gk + N * N, *wi = wm + N * N;
    real *t1 = wi + N * N, *t2 = t1 + N * N, *t3 = t2 + N * N, det;
    int i, j, l, it;
    copy(ak, s->a, N * N);
    copy(gk, s->g, N * N);
    copy(x, q, N * N);
    for (it = 0; it < SDA_MAXITER; ++it) {
        real dx, sx;
        mat_mul(gk, x, wm, N, N, N);
        for (i = 0; i < N; ++i) {
            wm[i * N + i] += 1;
        }
        if (!gj_inverse(wm, wi, N, &det)) {
            return 0;
        }
        mat_mul(wi, ak, t1, N, N, N);            /* (I + G H)^-1 A */
        mat_mul(ak, t1, t2, N, N, N);            /* A_next */
        mat_mul(wi, gk, t3, N, N, N);            /* (I + G H)^-1 G */
        mat_mul(ak, t3, wm, N, N, N);
        for (i = 0; i < N; ++i) {                /* G += A (I + G H)^-1 G A' */
            for (j = 0; j < N; ++j) {
                real v = 0;
                for (l = 0; l < N; ++l) {
                    v += wm[i * N + l] * ak[j * N + l];
                }
                t3[i * N + j] = v;
            }
        }
        for (i = 0; i < N * N; ++i) {
            gk[i] += t3[i];
        }
        symmetrize(gk);
        mat_mul(x, t1, wm, N, N, N);             /* H (I + G H)^-1 A */
        mat_mul_tn(ak, wm, t3, N, N, N);         /* A' H (I + G H)^-1 A */
        copy(ak, t2, N * N);
        for (i = 0; i < N * N; ++i) {
            x[i] += t3[i];
        }
        symmetrize(x);
        dx = fro(t3, N * N);
        sx = fro(x, N * N);
        if (!(sx <= R_MAX)) {
            return 0;
        }
        if (dx <= SDA_TOL * sx) {
            return 1;
        }
    }
    return 0;
}

/* The SDRE at x: Euler model, then the starts of the header comment in order. On success
 * s->P, s->Pp, s->Ppp and s->K take the new solution, the previous ones and the gain; on failure
 * they are left as they were. s->solve receives the @PU@_SOLVE_ status. */
static int sdre_solve(@P@_t *s, const real x[N])
{
    int attempt, candidate = 0, flags = 0, status = @PU@_SOLVE_NOT_STABILIZING;
@Q_SETUP@
    discretize_euler(s->a, s->b);
    s->iterations = 0;
    for (attempt = 0; status < 0 && attempt < 3; ++attempt) {
        if (attempt < 2) {
            if (!warm_start(attempt, s->warm, s->P, s->Pp, s->Ppp, s->xw)) {
                continue;
            }
        } else {
            flags |= @PU@_COLD_START;
            input_weight(s->b, s->g);
            if (!sda_dare(s, q, s->xw)) {
                status = @PU@_SOLVE_DIRECT_FAILED;
                break;
            }
        }
        status = hewer(s, q, s->xw, &candidate);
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
    if (!gain_dare(s, s->a, s->b, s->xw, s->kw)) {   /* certified above: R + Bd'P Bd > 0 */
        ++s->failures;
        return flags | @PU@_FAILED;
    }
    s->warm = keep_solution(s->P, s->Pp, s->Ppp, s->xw, s->warm, status == @PU@_SOLVE_WARM);
    copy(s->K, s->kw, M * N);
    return flags;
}
