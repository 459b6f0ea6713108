/* requires: chol chol_solve */
/* ==== SDC Kalman filter (thesis chapter 5) ==================================================
 *   At the current estimate x:   F = I + DT A(x),  G = DT B(x)         (Euler, as the thesis)
 *   predict:  x- = F x + G u,    P- = F P F' + Qd
 *   update:   H = C(x-),  S = H P- H' + Rv  (Cholesky; Rv = 0 allowed while S > 0)
 *             L = P- H' S^-1,    x = x- + L (y - H x-)
 *             P = (I - L H) P- (I - L H)' + L Rv L'                    (Joseph form)
 *   When S is not positive definite the update is skipped (x = x-, P = P-) and the step
 *   returns @PU@_NO_UPDATE. */

void @P@_reset(@P@_t *s)
{
    int i;
    for (i = 0; i < N; ++i) {
        s->x[i] = X0[i];
    }
    for (i = 0; i < N * N; ++i) {
        s->P[i] = P0[i];
    }
@KF_RESET_QD@    s->status = 0;
    s->steps = 0;
    s->skipped = 0;
}

void @P@_init(@P@_t *s)
{
    unsigned char *bytes = (unsigned char *)s;
    unsigned long i;
    for (i = 0; i < (unsigned long)sizeof(*s); ++i) {
        bytes[i] = 0;
    }
    @P@_reset(s);
}

int @P@_step(@P@_t *s, const real y[NY], const real *u)
{
    real *F = s->f, *Pp = s->pp, *H = s->h, *T = s->t, *S = s->s, *L = s->L;
    int i, j, l, flags = 0;
@KF_MODEL@
    /* F = I + DT A */
    for (i = 0; i < N * N; ++i) {
        F[i] *= DT;
    }
    for (i = 0; i < N; ++i) {
        F[i * N + i] += 1;
    }
    /* x- = F x (+ G u) */
    for (i = 0; i < N; ++i) {
        real v = 0;
        for (j = 0; j < N; ++j) {
            v += F[i * N + j] * s->x[j];
        }
        s->xp[i] = v;
    }
@KF_INPUT@
    /* P- = F P F' + Qd, symmetrized */
    for (i = 0; i < N; ++i) {
        for (j = 0; j < N; ++j) {
            real v = 0;
            for (l = 0; l < N; ++l) {
                v += F[i * N + l] * s->P[l * N + j];
            }
            T[i * N + j] = v;
        }
    }
    for (i = 0; i < N; ++i) {
        for (j = 0; j < N; ++j) {
            real v = @QD_ENTRY@;
            for (l = 0; l < N; ++l) {
                v += T[i * N + l] * F[j * N + l];
            }
            Pp[i * N + j] = v;
        }
    }
    for (i = 0; i < N; ++i) {
        for (j = 0; j < i; ++j) {
            const real v = (real)0.5 * (Pp[i * N + j] + Pp[j * N + i]);
            Pp[i * N + j] = v;
            Pp[j * N + i] = v;
        }
    }
    /* H = C(x-) */
    @P@_sdc_C(s->xp, H);
    /* T = P- H' (N x NY),  S = H P- H' + Rv (NY x NY) */
    for (i = 0; i < N; ++i) {
        for (j = 0; j < NY; ++j) {
            real v = 0;
            for (l = 0; l < N; ++l) {
                v += Pp[i * N + l] * H[j * N + l];
            }
            T[i * NY + j] = v;
        }
    }
    for (i = 0; i < NY; ++i) {
        for (j = 0; j < NY; ++j) {
            real v = RV[i * NY + j];
            for (l = 0; l < N; ++l) {
                v += H[i * N + l] * T[l * NY + j];
            }
            S[i * NY + j] = v;
        }
    }
    for (i = 0; i < NY; ++i) {
        for (j = 0; j < i; ++j) {
            const real v = (real)0.5 * (S[i * NY + j] + S[j * NY + i]);
            S[i * NY + j] = v;
            S[j * NY + i] = v;
        }
    }
    if (!cholesky(S, NY)) {
        for (i = 0; i < N; ++i) {
            s->x[i] = s->xp[i];
        }
        for (i = 0; i < N * N; ++i) {
            s->P[i] = Pp[i];
        }
        ++s->steps;
        ++s->skipped;
        s->status = @PU@_NO_UPDATE;
        return @PU@_NO_UPDATE;
    }
    /* L = P- H' S^-1: each row solves S l' = (P- H')' */
    for (i = 0; i < N; ++i) {
        real row[NY];
        for (j = 0; j < NY; ++j) {
            row[j] = T[i * NY + j];
        }
        cholesky_solve(S, row, NY);
        for (j = 0; j < NY; ++j) {
            L[i * NY + j] = row[j];
        }
    }
    /* x = x- + L (y - H x-) */
    for (j = 0; j < NY; ++j) {
        real v = y[j];
        for (l = 0; l < N; ++l) {
            v -= H[j * N + l] * s->xp[l];
        }
        s->innovation[j] = v;
    }
    for (i = 0; i < N; ++i) {
        real v = s->xp[i];
        for (j = 0; j < NY; ++j) {
            v += L[i * NY + j] * s->innovation[j];
        }
        s->x[i] = v;
    }
    /* P = (I - L H) P- (I - L H)' + L Rv L', symmetrized (F is reused for I - L H) */
    for (i = 0; i < N; ++i) {
        for (j = 0; j < N; ++j) {
            real v = (i == j);
            for (l = 0; l < NY; ++l) {
                v -= L[i * NY + l] * H[l * N + j];
            }
            F[i * N + j] = v;
        }
    }
    for (i = 0; i < N; ++i) {
        for (j = 0; j < N; ++j) {
            real v = 0;
            for (l = 0; l < N; ++l) {
                v += F[i * N + l] * Pp[l * N + j];
            }
            T[i * N + j] = v;
        }
    }
    for (i = 0; i < N; ++i) {
        for (j = 0; j <= i; ++j) {
            real v = 0;
            for (l = 0; l < N; ++l) {
                v += T[i * N + l] * F[j * N + l];
            }
@KF_JOSEPH_RV@            s->P[i * N + j] = v;
            s->P[j * N + i] = v;
        }
    }
    ++s->steps;
    s->status = flags;
    return flags;
}
