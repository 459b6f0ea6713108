/* requires: */
/* SIDX[i][j]: position of P(i, j) = P(j, i) among the NS unknowns of a symmetric matrix. */
static const unsigned char SIDX[N][N] = {
@SIDX@
};
