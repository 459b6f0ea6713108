/* requires: */
/* Solve L L' x = b in place, L from cholesky(). */
static void cholesky_solve(const real *l, real *b, int n)
{
    int i, k;
    for (i = 0; i < n; ++i) {
        real v = b[i];
        for (k = 0; k < i; ++k) {
            v -= l[i * n + k] * b[k];
        }
        b[i] = v / l[i * n + i];
    }
    for (i = n - 1; i >= 0; --i) {
        real v = b[i];
        for (k = i + 1; k < n; ++k) {
            v -= l[k * n + i] * b[k];
        }
        b[i] = v / l[i * n + i];
    }
}
