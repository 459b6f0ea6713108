/* requires: sym_index lu */
/* Discrete Lyapunov (Stein) equation  Ac' P Ac - P + W = 0  for symmetric P, as the NS x NS
 * linear system of the symmetric Kronecker form, solved by LU with partial pivoting.
 * Equation (i, j), i <= j:  sum_kl Ac(k, i) P(k, l) Ac(l, j) - P(i, j) = -W(i, j).
 * Fixed cost: NS^3/3 + N^2 NS multiply-adds. Returns 0 when singular. */
static int lyapunov_d(const real ac[N * N], const real w[N * N], real p[N * N],
                      real sys[NS * NS], real rhs[NS])
{
    int i, j, k, l;
    for (i = 0; i < NS * NS; ++i) {
        sys[i] = 0;
    }
    for (i = 0; i < N; ++i) {
        for (j = i; j < N; ++j) {
            real *row = sys + SIDX[i][j] * NS;
            for (k = 0; k < N; ++k) {
                const real aki = ac[k * N + i];
                if (aki != 0) {
                    for (l = 0; l < N; ++l) {
                        row[SIDX[k][l]] += aki * ac[l * N + j];
                    }
                }
            }
            row[SIDX[i][j]] -= 1;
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
