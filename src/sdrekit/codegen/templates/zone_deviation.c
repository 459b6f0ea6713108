/* requires: */
/* MET-SDRE linear zone:  ||A(x) - A(0)||_@ZONE_NORM_NAME@ <= ZONE_BOUND, where the model is closest
 * to its linearization. Inside it the embedded gain K_ZONE is applied. */
static int in_linear_zone(@P@_t *s, const real x[N])
{
    int i, j;
    real d = 0;
    @P@_sdc(x, s->a, s->b);
@ZONE_NORM@
}
