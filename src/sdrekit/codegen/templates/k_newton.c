/* requires: pd copy */
/* ==== shared by Newton-Kleinman and Hewer (the rules of sdrekit._jit.algorithm) ============= */

/* c = a b  (a: r x k, b: k x q) */
static void mat_mul(const real *a, const real *b, real *c, int r, int k, int q)
{
    int i, j, l;
    for (i = 0; i < r; ++i) {
        for (j = 0; j < q; ++j) {
            real v = 0;
            for (l = 0; l < k; ++l) {
                v += a[i * k + l] * b[l * q + j];
            }
            c[i * q + j] = v;
        }
    }
}

/* c = a' b  (a: k x r, b: k x q) */
static void mat_mul_tn(const real *a, const real *b, real *c, int k, int r, int q)
{
    int i, j, l;
    for (i = 0; i < r; ++i) {
        for (j = 0; j < q; ++j) {
            real v = 0;
            for (l = 0; l < k; ++l) {
                v += a[l * r + i] * b[l * q + j];
            }
            c[i * q + j] = v;
        }
    }
}

/* Frobenius norm of count reals */
static real fro(const real *a, int count)
{
    real s = 0;
    int i;
    for (i = 0; i < count; ++i) {
        s += a[i] * a[i];
    }
    return R_SQRT(s);
}

/* a <- (a + a') / 2 for an N x N matrix */
static void symmetrize(real a[N * N])
{
    int i, j;
    for (i = 0; i < N; ++i) {
        for (j = i + 1; j < N; ++j) {
            const real v = (real)0.5 * (a[i * N + j] + a[j * N + i]);
            a[i * N + j] = v;
            a[j * N + i] = v;
        }
    }
}

/* The start of attempt 0 or 1 in xw: 0, the next solution predicted from the last ones,
 * 3 P - 3 Pp + Ppp (warm >= 3, error third order in the step) or 2 P - Pp (warm == 2); 1, the
 * last solution P (P_INIT after a reset). Returns 0 when attempt 0 has no two solutions. */
static int warm_start(int attempt, int warm, const real p[N * N], const real pp[N * N],
                      const real ppp[N * N], real xw[N * N])
{
    int i;
    if (attempt == 1) {
        copy(xw, p, N * N);
        return 1;
    }
    if (warm < 2) {
        return 0;
    }
    for (i = 0; i < N * N; ++i) {
        xw[i] = warm >= 3 ? 3 * (p[i] - pp[i]) + ppp[i] : 2 * p[i] - pp[i];
    }
    return 1;
}

/* Accept xw: Ppp <- Pp <- P <- xw. Returns the warm level after it: one more (at most 3) when
 * the solve continued the sequence (SOLVE_WARM), else 1. */
static int keep_solution(real p[N * N], real pp[N * N], real ppp[N * N], const real xw[N * N],
                         int warm, int continued)
{
    copy(ppp, pp, N * N);
    copy(pp, p, N * N);
    copy(p, xw, N * N);
    return continued ? (warm < 3 ? warm + 1 : 3) : 1;
}

/* G = B R^-1 B' */
static void input_weight(const real b[N * M], real g[N * N])
{
    int i, j, k, l;
    for (i = 0; i < N; ++i) {
        for (j = 0; j < N; ++j) {
            real v = 0;
            for (k = 0; k < M; ++k) {
                for (l = 0; l < M; ++l) {
                    v += b[i * M + k] * R_INV[k * M + l] * b[j * M + l];
                }
            }
            g[i * N + j] = v;
        }
    }
    symmetrize(g);
}
