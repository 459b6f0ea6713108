/* requires: */
/* Solve a x = b in place (a: n x n row-major, overwritten; b: in b, out x) by Gaussian
 * elimination with partial pivoting. Returns 0 when a pivot is below n eps max|a_ij|, i.e. a is
 * singular in working precision (or holds NaN). Cost: n^3/3 + n^2 multiply-adds. */
static int lu_solve(real *a, real *b, int n)
{
    int i, j, k;
    real scale = 0;
    for (i = 0; i < n * n; ++i) {
        const real v = R_ABS(a[i]);
        if (v > scale) {
            scale = v;
        }
    }
    if (!(scale > 0) || !(scale <= R_MAX)) {
        return 0;
    }
    for (k = 0; k < n; ++k) {
        int p = k;
        real best = R_ABS(a[k * n + k]);
        for (i = k + 1; i < n; ++i) {
            const real v = R_ABS(a[i * n + k]);
            if (v > best) {
                best = v;
                p = i;
            }
        }
        if (!(best > (real)n * R_EPS * scale)) {
            return 0;
        }
        if (p != k) {
            real t;
            for (j = k; j < n; ++j) {
                t = a[k * n + j];
                a[k * n + j] = a[p * n + j];
                a[p * n + j] = t;
            }
            t = b[k];
            b[k] = b[p];
            b[p] = t;
        }
        for (i = k + 1; i < n; ++i) {
            const real f = a[i * n + k] / a[k * n + k];
            if (f != 0) {
                for (j = k + 1; j < n; ++j) {
                    a[i * n + j] -= f * a[k * n + j];
                }
                b[i] -= f * b[k];
            }
        }
    }
    for (i = n - 1; i >= 0; --i) {
        real v = b[i];
        for (j = i + 1; j < n; ++j) {
            v -= a[i * n + j] * b[j];
        }
        b[i] = v / a[i * n + i];
    }
    return 1;
}
