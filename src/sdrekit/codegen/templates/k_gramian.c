/* requires: lu */
/* Inverse Gramian weight (thesis section 4.2 and (5.12)):  W = (As' As)^-1  on the states whose
 * row of A(x) is not identically zero, As = A(x) restricted to those rows and columns, and
 * GRAMIAN_FILL on the diagonal of the zero-row states. Computed as X X' with X = As^-1 (LU on
 * each unit vector), which is better conditioned than inverting As' As. Returns 0 when As is
 * singular in working precision. work: 2 N^2 + N reals. */
static int inverse_gramian(const real a[N * N], real w[N * N], real work[2 * N * N + N])
{
    int keep[N];
    int i, j, k, c, nk = 0;
    real *x = work;          /* X = As^-1, column by column (nk x nk, row-major) */
    real *lu = work + N * N; /* copy of As for each solve */
    real *e = work + 2 * N * N;
    for (i = 0; i < N; ++i) {
        int nonzero = 0;
        for (j = 0; j < N; ++j) {
            nonzero |= (a[i * N + j] != 0);
        }
        if (nonzero) {
            keep[nk++] = i;
        }
    }
    if (nk == 0) {
        return 0;
    }
    for (c = 0; c < nk; ++c) {
        for (i = 0; i < nk; ++i) {
            for (j = 0; j < nk; ++j) {
                lu[i * nk + j] = a[keep[i] * N + keep[j]];
            }
            e[i] = (i == c);
        }
        if (!lu_solve(lu, e, nk)) {
            return 0;
        }
        for (i = 0; i < nk; ++i) {
            x[i * nk + c] = e[i];
        }
    }
    for (i = 0; i < N * N; ++i) {
        w[i] = 0;
    }
    for (i = 0; i < N; ++i) {
        w[i * N + i] = GRAMIAN_FILL;
    }
    for (i = 0; i < nk; ++i) {
        for (j = 0; j < nk; ++j) {
            real v = 0;
            for (k = 0; k < nk; ++k) {
                v += x[i * nk + k] * x[j * nk + k];
            }
            w[keep[i] * N + keep[j]] = v;
        }
    }
    return 1;
}
