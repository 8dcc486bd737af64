/* Timing statistics of the loop: min / mean / max / std and a fixed-bin histogram.
 * Fixed arrays, no allocation: safe to update every step. */
#ifndef RT_STATS_H
#define RT_STATS_H

#include <stddef.h>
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
/* The q-quantile (0..1) from the histogram: the upper edge of its bin (the maximum when it
 * lies beyond the last bin); 0 without samples or histogram. */
int64_t rt_series_percentile_ns(const rt_series_t *s, double q);
/* The histogram's counts, comma-separated (the last: everything beyond). */
void rt_series_bins_text(const rt_series_t *s, char *buf, size_t size);

#endif /* RT_STATS_H */
