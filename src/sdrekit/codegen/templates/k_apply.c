/* requires: */
/* u = -K x@SAT_DOC@. Returns @PU@_SATURATED when an input was clipped. */
static int apply_gain(const real k[M * N], const real x[N], real u[M])
{
    int i, j, flags = 0;
    for (i = 0; i < M; ++i) {
        real v = 0;
        for (j = 0; j < N; ++j) {
            v -= k[i * N + j] * x[j];
        }
@SATURATE@        u[i] = v;
    }
    return flags;
}
