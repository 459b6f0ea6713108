/* requires: pd lyap_c care_parts lyap_rhs */
/* ==== SDRE at a frozen state: Newton-Kleinman on the CARE ====================================
 *   CARE:  A'P + P A - P B R^-1 B'P + Q = 0,   K = R^-1 B'P,   u = -K x
 *   From a stabilizing K_0, for k = 0, 1, ...:
 *     (A - B K_k)' P_k+1 + P_k+1 (A - B K_k) = -(Q + K_k' R K_k)        (Lyapunov, lyapunov_c)
 *     K_k+1 = R^-1 B' P_k+1
 *   stopping when ||P_k+1 - P_k||_F <= NEWTON_TOL ||P_k+1||_F, when the change is below
 *   NEWTON_STALL but no longer halves (the rounding level: quadratic convergence has ended),
 *   or after NEWTON_MAX_ITER solves.
 *   Certificate (Cholesky): P_k+1 > 0 proves A - B K_k+1 Hurwitz, since with D = K_k+1 - K_k
 *     (A - B K_k+1)' P_k+1 + P_k+1 (A - B K_k+1) = -(Q + K_k+1' R K_k+1 + D' R D) < 0  (Q > 0).
 *   If A - B K_0 is not Hurwitz, P_1 is not positive definite and the attempt fails. */

/* K = R^-1 B' P */
static void gain_care(const real b[N * M], const real p[N * N], real k[M * N])
{
    real btp[M * N];
    int i, j, l;
    for (i = 0; i < M; ++i) {
        for (j = 0; j < N; ++j) {
            real v = 0;
            for (l = 0; l < N; ++l) {
                v += b[l * M + i] * p[l * N + j];
            }
            btp[i * N + j] = v;
        }
    }
    for (i = 0; i < M; ++i) {
        for (j = 0; j < N; ++j) {
            real v = 0;
            for (l = 0; l < M; ++l) {
                v += R_INV[i * M + l] * btp[l * N + j];
            }
            k[i * N + j] = v;
        }
    }
}

/* Newton-Kleinman from s->kw (K_0 in, final gain out) and s->pw (the P that K_0 came from when
 * warm, else ignored; final P out). Returns the number of Lyapunov solves, negated when an
 * iterate failed its certificate; *converged tells whether the iterations stopped before the
 * budget (NEWTON_TOL or NEWTON_STALL). */
static int newton_kleinman(@P@_t *s, const real q[N * N], int warm, int *converged)
{
    int it;
    real previous = R_MAX;
    *converged = 0;
    for (it = 1; it <= NEWTON_MAX_ITER; ++it) {
        real change;
        closed_loop(s->a, s->b, s->kw, s->ac);
        lyapunov_rhs(q, s->kw, s->w);
        if (!lyapunov_c(s->ac, s->w, s->pn, s->sys, s->rhs) || !positive_definite(s->pn, s->chk)) {
            return -it;
        }
        change = (warm || it > 1) ? relative_change(s->pn, s->pw) : R_MAX;
        copy(s->pw, s->pn, N * N);
        gain_care(s->b, s->pw, s->kw);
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
    copy(s->pw, s->P, N * N);
    gain_care(s->b, s->pw, s->kw);            /* warm start: K_0 = R^-1 B(x)' P_previous */
    it = newton_kleinman(s, q, 1, &converged);
    s->iterations = it < 0 ? -it : it;
    if (it < 0) {
        flags |= @PU@_COLD_START;
        copy(s->kw, K_COLD, M * N);           /* cold start: the embedded stabilizing gain */
        it = newton_kleinman(s, q, 0, &converged);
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
