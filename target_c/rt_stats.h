/* Timing statistics of the loop: min / mean / max / std, a coarse fixed-bin histogram (the
 * status line's) and a fine one for percentiles: 1 us bins below 1.024 ms, then 64 bins per
 * octave (1.6 %) up to ~67 s, beyond that one bin bounded by the exact maximum. Percentiles
 * are exact to the microsecond below 1.024 ms (values are floored to the us, as cyclictest
 * does), to 1/64 above. Fixed arrays, no allocation: safe to update every step. */
#ifndef RT_STATS_H
#define RT_STATS_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#define RT_STATS_N_BINS (20u)
#define RT_STATS_LINEAR_US (1024u) /* 1 us bins for 0 .. 1023 us */
#define RT_STATS_SUB_BITS (6u)     /* 64 bins per octave above */
#define RT_STATS_OCTAVES (16u)     /* 1.024 ms .. 67 s */
#define RT_STATS_N_FINE (RT_STATS_LINEAR_US + (RT_STATS_OCTAVES << RT_STATS_SUB_BITS))
#define RT_STATS_REFRESH (1024u)   /* percentiles recomputed every this many samples */

/* What the A2L measures (target.wake_latency.pct, target.tet.pct): refreshed every
 * RT_STATS_REFRESH samples and by rt_series_refresh; max_ns and count are always current
 * at a refresh. */
typedef struct {
    int64_t p50_ns;
    int64_t p99_ns;
    int64_t p999_ns;
    int64_t max_ns;
    uint64_t count;
} rt_percentiles_t;

typedef struct {
    const char *name;
    uint64_t count;
    int64_t min_ns;
    int64_t max_ns;
    double sum_ns;
    double sum_sq_ns2;
    int64_t bin_width_ns; /* 0: no histogram (signed quantities) */
    uint64_t bins[RT_STATS_N_BINS + 1u]; /* last bin: everything beyond */
    uint64_t fine[RT_STATS_N_FINE + 1u];  /* last bin: beyond ~67 s, bounded by max_ns */
    rt_percentiles_t pct;
} rt_series_t;

void rt_series_initialize(rt_series_t *s, const char *name, int64_t bin_width_ns);
void rt_series_add(rt_series_t *s, int64_t value_ns);
double rt_series_mean_ns(const rt_series_t *s);
double rt_series_std_ns(const rt_series_t *s);
void rt_series_print(const rt_series_t *s, FILE *out);
/* The q-quantile (0..1), nearest rank, from the fine histogram: the lower edge of the bin
 * holding it, within [min, max] (q = 1: the maximum); 0 without samples or histogram. */
int64_t rt_series_percentile_ns(const rt_series_t *s, double q);
/* Recompute s->pct now (the loop does it every RT_STATS_REFRESH samples). */
void rt_series_refresh(rt_series_t *s);
/* Bin of the fine histogram for a value, and the lower edge of a bin (exposed for tests). */
uint32_t rt_series_fine_bin(int64_t value_ns);
int64_t rt_series_fine_edge_ns(uint32_t bin);
/* The histogram's counts, comma-separated (the last: everything beyond). */
void rt_series_bins_text(const rt_series_t *s, char *buf, size_t size);

#endif /* RT_STATS_H */
