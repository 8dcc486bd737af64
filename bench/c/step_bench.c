/*
 * Step-cost benchmark: the chained 1 kHz model step, as the target calls it.
 * Reads a profile of model inputs (raw little-endian doubles, n_steps x N_IN), replays it
 * `repeats` times through sewt_model_step and prints the mean ns per step. The checksum
 * of the outputs is printed so the compiler cannot drop the work.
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
    printf("%.3f %.17g\n", (t1 - t0) / (double)(n * repeats), checksum);
    free(profile);
    return 0;
}
