/* requires: */
/* W = Q + K' R K */
static void lyapunov_rhs(const real q[N * N], const real k[M * N], real w[N * N])
{
    real rk[M * N];
    int i, j, l;
    for (i = 0; i < M; ++i) {
        for (j = 0; j < N; ++j) {
            real v = 0;
            for (l = 0; l < M; ++l) {
                v += R_W[i * M + l] * k[l * N + j];
            }
            rk[i * N + j] = v;
        }
    }
    for (i = 0; i < N; ++i) {
        for (j = i; j < N; ++j) {
            real v = q[i * N + j];
            for (l = 0; l < M; ++l) {
                v += k[l * N + i] * rk[l * N + j];
            }
            w[i * N + j] = v;
            w[j * N + i] = v;
        }
    }
}

/* ||a - b||_F / ||a||_F: the relative change that stops the iterations. */
static real relative_change(const real a[N * N], const real b[N * N])
{
    real num = 0, den = 0;
    int i;
    for (i = 0; i < N * N; ++i) {
        const real d = a[i] - b[i];
        num += d * d;
        den += a[i] * a[i];
    }
    return den > 0 ? R_SQRT(num / den) : R_MAX;
}
