/* requires: */
/* Cholesky factor a = L L' in place (lower triangle of the n x n row-major a). Returns 1 when a
 * is positive definite (every pivot > 0 and finite), 0 otherwise: this is the definiteness test
 * that certifies the Riccati iterates. Cost: n^3/6 multiply-adds and n square roots. */
static int cholesky(real *a, int n)
{
    int i, j, k;
    for (j = 0; j < n; ++j) {
        real d = a[j * n + j];
        for (k = 0; k < j; ++k) {
            d -= a[j * n + k] * a[j * n + k];
        }
        if (!(d > 0) || !(d <= R_MAX)) {
            return 0;
        }
        d = R_SQRT(d);
        a[j * n + j] = d;
        for (i = j + 1; i < n; ++i) {
            real v = a[i * n + j];
            for (k = 0; k < j; ++k) {
                v -= a[i * n + k] * a[j * n + k];
            }
            a[i * n + j] = v / d;
        }
    }
    return 1;
}
