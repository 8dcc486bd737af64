/*
 * Step-cost benchmark: the chained 1 kHz model step, as the target calls it.
 * Reads a profile of model inputs (raw little-endian doubles, n_steps x N_IN), replays it
 * `repeats` times through sewt_model_step and prints the mean ns per step, then the
 * checksum of the outputs (so the compiler cannot drop the work), then the median of the
 * steps timed one by one (one more pass).
 *
 * usage: step_bench PROFILE REPEATS
 */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "sewt_model.h"

static double now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e9 + (double)ts.tv_nsec;
}

static long load_profile(const char *path, sewt_model_in_t **out)
{
    FILE *f = fopen(path, "rb");
    long n_bytes, n;
    if (f == NULL || fseek(f, 0, SEEK_END) != 0) {
        return -1;
    }
    n_bytes = ftell(f);
    rewind(f);
    n = n_bytes / (long)sizeof(sewt_model_in_t);
    *out = malloc((size_t)n * sizeof(sewt_model_in_t));
    if (*out == NULL || fread(*out, sizeof(sewt_model_in_t), (size_t)n, f) != (size_t)n) {
        n = -1;
    }
    fclose(f);
    return n;
}

static int by_value(const void *a, const void *b)
{
    const double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* The median of single steps timed one by one: a step interrupted by other work on a loaded
 * machine is one slow sample, not a slower mean. */
static double median_step_ns(sewt_model_t *model, const sewt_model_in_t *profile, long n,
                             double *checksum)
{
    sewt_model_out_t out;
    double *dt = malloc((size_t)n * sizeof *dt), median;
    if (dt == NULL) {
        return -1.0;
    }
    sewt_model_initialize(model);
    for (long k = 0; k < n; ++k) {
        const double t0 = now_ns();
        sewt_model_step(model, &profile[k], &out);
        dt[k] = now_ns() - t0;
        *checksum += out.flap1_cmd_rad;
    }
    qsort(dt, (size_t)n, sizeof *dt, by_value);
    median = dt[n / 2];
    free(dt);
    return median;
}

int main(int argc, char **argv)
{
    static sewt_model_t model;
    sewt_model_in_t *profile = NULL;
    sewt_model_out_t out;
    double checksum = 0.0, t0, t1;
    long n, r, k, repeats;
    if (argc != 3 || (n = load_profile(argv[1], &profile)) <= 0) {
        fprintf(stderr, "usage: %s PROFILE REPEATS\n", argv[0]);
        return 2;
    }
    repeats = atol(argv[2]);
    sewt_model_initialize(&model);
    t0 = now_ns();
    for (r = 0; r < repeats; ++r) {
        for (k = 0; k < n; ++k) {
            sewt_model_step(&model, &profile[k], &out);
            checksum += out.flap1_cmd_rad;
        }
    }
    t1 = now_ns();
    const double median = median_step_ns(&model, profile, n, &checksum);
    /* mean, checksum, median of single steps */
    printf("%.3f %.17g %.3f\n", (t1 - t0) / (double)(n * repeats), checksum, median);
    free(profile);
    return 0;
}
