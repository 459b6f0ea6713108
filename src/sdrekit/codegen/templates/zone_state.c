/* requires: */
/* MET-SDRE linear zone (thesis section 4.3, fig 4.13):  |x[ZONE_STATE]| < ZONE_BOUND.
 * Inside it the embedded gain K_ZONE is applied and no Riccati equation is solved. */
static int in_linear_zone(@P@_t *s, const real x[N])
{
    (void)s;
    return R_ABS(x[ZONE_STATE]) < ZONE_BOUND;
}
