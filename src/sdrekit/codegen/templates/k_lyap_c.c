/* requires: sym_index lu */
/* Continuous Lyapunov equation  Ac' P + P Ac + W = 0  for symmetric P (W symmetric), as the
 * NS x NS linear system of the symmetric Kronecker form, solved by LU with partial pivoting.
 * Equation (i, j), i <= j:  sum_k Ac(k, i) P(k, j) + sum_k P(i, k) Ac(k, j) = -W(i, j).
 * Fixed cost: NS^3/3 + N NS multiply-adds (NS = N(N+1)/2). Returns 0 when singular. */
static int lyapunov_c(const real ac[N * N], const real w[N * N], real p[N * N],
                      real sys[NS * NS], real rhs[NS])
{
    int i, j, k;
    for (i = 0; i < NS * NS; ++i) {
        sys[i] = 0;
    }
    for (i = 0; i < N; ++i) {
        for (j = i; j < N; ++j) {
            real *row = sys + SIDX[i][j] * NS;
            for (k = 0; k < N; ++k) {
                row[SIDX[k][j]] += ac[k * N + i];
                row[SIDX[i][k]] += ac[k * N + j];
            }
            rhs[SIDX[i][j]] = -w[i * N + j];
        }
    }
    if (!lu_solve(sys, rhs, NS)) {
        return 0;
    }
    for (i = 0; i < N; ++i) {
        for (j = 0; j < N; ++j) {
            p[i * N + j] = rhs[SIDX[i][j]];
        }
    }
    return 1;
}
