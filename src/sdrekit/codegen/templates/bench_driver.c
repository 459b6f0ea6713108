/* Timing and instruction-count harness for sdrekit's benchmark; not part of the library. */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "@P@.h"

static @P@_t bench_state;

static double now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e9 + (double)ts.tv_nsec;
}

static int one_step(const @P@_real *v, @P@_real *out)
{
@BENCH_STEP@
}

/* One untimed pass from init recording the work per step (iters, flags), then `repeats` timed
 * passes from init over the same inputs; out[r] = mean ns per step of pass r. */
double @P@_bench(const @P@_real *inputs, int count, int repeats, double *out, int *iters,
                 int *flags)
{
    @P@_real res[@BENCH_OUT@];
    double sum = 0;
    int r, k;
    @P@_init(&bench_state);
    for (k = 0; k < count; ++k) {
        flags[k] = one_step(inputs + (long)k * @BENCH_IN@, res);
        iters[k] = @BENCH_ITERS@;
    }
    for (r = 0; r < repeats; ++r) {
        double t0;
        @P@_init(&bench_state);
        t0 = now_ns();
        for (k = 0; k < count; ++k) {
            one_step(inputs + (long)k * @BENCH_IN@, res);
            sum += res[0];
        }
        out[r] = (now_ns() - t0) / count;
    }
    return sum;
}

/* For valgrind: `prog FILE` steps through the inputs stored in FILE (count, then the values). */
int main(int argc, char **argv)
{
    FILE *f;
    int count, k;
    @P@_real *inputs, res[@BENCH_OUT@];
    if (argc != 2 || !(f = fopen(argv[1], "rb")) || fread(&count, sizeof count, 1, f) != 1) {
        return 2;
    }
    inputs = malloc(sizeof *inputs * (size_t)count * @BENCH_IN@);
    if (!inputs || fread(inputs, sizeof *inputs, (size_t)count * @BENCH_IN@, f)
        != (size_t)count * @BENCH_IN@) {
        return 2;
    }
    fclose(f);
    @P@_init(&bench_state);
    for (k = 0; k < count; ++k) {
        one_step(inputs + (long)k * @BENCH_IN@, res);
        printf("%d %d\n", @BENCH_ITERS@, bench_state.status);
    }
    free(inputs);
    return 0;
}
