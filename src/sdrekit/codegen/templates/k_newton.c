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

/* The first Newton start, the next solution predicted from the last ones: xw = 3 P - 3 Pp + Ppp
 * (warm >= 3, error third order in the step) or 2 P - Pp (warm == 2). */
static void extrapolate(const real p[N * N], const real pp[N * N], const real ppp[N * N],
                        int warm, real xw[N * N])
{
    int i;
    for (i = 0; i < N * N; ++i) {
        xw[i] = warm >= 3 ? 3 * (p[i] - pp[i]) + ppp[i] : 2 * p[i] - pp[i];
    }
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
