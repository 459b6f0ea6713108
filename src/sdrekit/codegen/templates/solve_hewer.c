/* requires: pd lyap_d care_parts lyap_rhs dare_parts */
/* ==== SDRE at a frozen state: Hewer's method on the DARE =====================================
 *   Model: Ad = I + DT A(x), Bd = DT B(x)  (Euler, thesis (4.18)-(4.19))
 *   DARE:  P = Ad'P Ad - Ad'P Bd (R + Bd'P Bd)^-1 Bd'P Ad + Q,   K = (R + Bd'P Bd)^-1 Bd'P Ad
 *   From a stabilizing K_0, for k = 0, 1, ...:
 *     (Ad - Bd K_k)' P_k+1 (Ad - Bd K_k) - P_k+1 = -(Q + K_k' R K_k)      (Stein, lyapunov_d)
 *     K_k+1 = (R + Bd'P_k+1 Bd)^-1 Bd'P_k+1 Ad
 *   stopping when ||P_k+1 - P_k||_F <= NEWTON_TOL ||P_k+1||_F, when the change is below
 *   NEWTON_STALL but no longer halves (the rounding level: quadratic convergence has ended),
 *   or after NEWTON_MAX_ITER solves.
 *   Certificate (Cholesky): P_k+1 > 0 proves Ad - Bd K_k+1 Schur stable, since with
 *   D = K_k+1 - K_k and G = R + Bd'P_k+1 Bd
 *     (Ad - Bd K_k+1)' P_k+1 (Ad - Bd K_k+1) - P_k+1 = -(Q + K_k+1' R K_k+1 + D' G D) < 0. */

/* Hewer from s->kw (K_0 in, final gain out) and s->pw (the P that K_0 came from when warm;
 * final P out). Returns the number of Stein solves, negated when an iterate failed its
 * certificate; *converged as in newton_kleinman. */
static int hewer(@P@_t *s, const real q[N * N], int warm, int *converged)
{
    int it;
    real previous = R_MAX;
    *converged = 0;
    for (it = 1; it <= NEWTON_MAX_ITER; ++it) {
        real change;
        closed_loop(s->a, s->b, s->kw, s->ac);
        lyapunov_rhs(q, s->kw, s->w);
        if (!lyapunov_d(s->ac, s->w, s->pn, s->sys, s->rhs) || !positive_definite(s->pn, s->chk)) {
            return -it;
        }
        change = (warm || it > 1) ? relative_change(s->pn, s->pw) : R_MAX;
        copy(s->pw, s->pn, N * N);
        if (!gain_dare(s, s->a, s->b, s->pw, s->kw)) {
            return -it;
        }
        if (change <= NEWTON_TOL || (change <= NEWTON_STALL && change > (real)0.5 * previous)) {
            *converged = 1;   /* at the tolerance, or at the rounding level (no more progress) */
            return it;
        }
        previous = change;
    }
    return NEWTON_MAX_ITER;
}

/* The SDRE at x: warm start from the previous P, then a cold start from K_COLD. On success
 * s->P and s->K take the new solution and gain; on failure they are left as they were. */
static int sdre_solve(@P@_t *s, const real x[N])
{
    int it, converged = 0, flags = 0;
@Q_SETUP@
    discretize_euler(s->a, s->b);
    copy(s->pw, s->P, N * N);
    if (!gain_dare(s, s->a, s->b, s->pw, s->kw)) {   /* warm start: K_0 from P_previous */
        copy(s->kw, K_COLD, M * N);
    }
    it = hewer(s, q, 1, &converged);
    s->iterations = it < 0 ? -it : it;
    if (it < 0) {
        flags |= @PU@_COLD_START;
        copy(s->kw, K_COLD, M * N);           /* cold start: the embedded stabilizing gain */
        it = hewer(s, q, 0, &converged);
        s->iterations += it < 0 ? -it : it;
        if (it < 0) {
            ++s->failures;
            return flags | @PU@_FAILED;
        }
    }
    if (!converged) {
        flags |= @PU@_NOT_CONVERGED;
    }
    copy(s->P, s->pw, N * N);
    copy(s->K, s->kw, M * N);
    return flags;
}
