/* Timing statistics of the loop: min / mean / max / std and a fixed-bin histogram.
 * Fixed arrays, no allocation: safe to update every step. */
#ifndef RT_STATS_H
#define RT_STATS_H

#include <stdint.h>
#include <stdio.h>

#define RT_STATS_N_BINS (20u)

typedef struct {
    const char *name;
    uint64_t count;
    int64_t min_ns;
    int64_t max_ns;
    double sum_ns;
    double sum_sq_ns2;
    int64_t bin_width_ns; /* 0: no histogram (signed quantities) */
    uint64_t bins[RT_STATS_N_BINS + 1u]; /* last bin: everything beyond */
} rt_series_t;

void rt_series_initialize(rt_series_t *s, const char *name, int64_t bin_width_ns);
void rt_series_add(rt_series_t *s, int64_t value_ns);
double rt_series_mean_ns(const rt_series_t *s);
double rt_series_std_ns(const rt_series_t *s);
void rt_series_print(const rt_series_t *s, FILE *out);

#endif /* RT_STATS_H */
