#include "rt_stats.h"

#include <math.h>
#include <string.h>

void rt_series_initialize(rt_series_t *s, const char *name, int64_t bin_width_ns)
{
    memset(s, 0, sizeof *s); /* not a zero struct copied: it is 17 KB */
    s->name = name;
    s->bin_width_ns = bin_width_ns;
    s->min_ns = INT64_MAX;
    s->max_ns = INT64_MIN;
}

uint32_t rt_series_fine_bin(int64_t value_ns)
{
    const int64_t us = value_ns < 0 ? 0 : value_ns / 1000;
    if (us < (int64_t)RT_STATS_LINEAR_US) {
        return (uint32_t)us;
    }
    /* octave o holds [1024 << o, 2048 << o) us; its 64 bins are the 6 bits below the top */
    uint32_t top = 10u;
    while (top < 63u && (us >> (top + 1u)) != 0) {
        ++top;
    }
    const uint32_t octave = top - 10u;
    if (octave >= RT_STATS_OCTAVES) {
        return RT_STATS_N_FINE;
    }
    const uint32_t sub = (uint32_t)(us >> (top - RT_STATS_SUB_BITS)) - (1u << RT_STATS_SUB_BITS);
    return RT_STATS_LINEAR_US + (octave << RT_STATS_SUB_BITS) + sub;
}

int64_t rt_series_fine_edge_ns(uint32_t bin)
{
    if (bin < RT_STATS_LINEAR_US) {
        return (int64_t)bin * 1000;
    }
    if (bin >= RT_STATS_N_FINE) {
        return (int64_t)((uint64_t)RT_STATS_LINEAR_US << RT_STATS_OCTAVES) * 1000;
    }
    const uint32_t k = bin - RT_STATS_LINEAR_US;
    const uint32_t octave = k >> RT_STATS_SUB_BITS;
    const uint32_t sub = k & ((1u << RT_STATS_SUB_BITS) - 1u);
    const int64_t us = (int64_t)((1u << RT_STATS_SUB_BITS) + sub) << (octave + 10u - RT_STATS_SUB_BITS);
    return us * 1000;
}

static void add_to_histogram(rt_series_t *s, int64_t value_ns)
{
    if (s->bin_width_ns <= 0) {
        return;
    }
    s->fine[rt_series_fine_bin(value_ns)]++;
    int64_t bin = value_ns < 0 ? 0 : value_ns / s->bin_width_ns;
    if (bin > (int64_t)RT_STATS_N_BINS) {
        bin = (int64_t)RT_STATS_N_BINS;
    }
    s->bins[bin]++;
}

void rt_series_add(rt_series_t *s, int64_t value_ns)
{
    s->count++;
    if (value_ns < s->min_ns) {
        s->min_ns = value_ns;
    }
    if (value_ns > s->max_ns) {
        s->max_ns = value_ns;
    }
    const double v = (double)value_ns;
    s->sum_ns += v;
    s->sum_sq_ns2 += v * v;
    add_to_histogram(s, value_ns);
    if (s->bin_width_ns > 0 && s->count % RT_STATS_REFRESH == 0u) {
        rt_series_refresh(s);
    }
}

void rt_series_refresh(rt_series_t *s)
{
    s->pct.p50_ns = rt_series_percentile_ns(s, 0.50);
    s->pct.p99_ns = rt_series_percentile_ns(s, 0.99);
    s->pct.p999_ns = rt_series_percentile_ns(s, 0.999);
    s->pct.max_ns = s->count ? s->max_ns : 0;
    s->pct.count = s->count;
}

double rt_series_mean_ns(const rt_series_t *s)
{
    return s->count ? s->sum_ns / (double)s->count : 0.0;
}

double rt_series_std_ns(const rt_series_t *s)
{
    if (s->count < 2u) {
        return 0.0;
    }
    const double mean = rt_series_mean_ns(s);
    const double var = s->sum_sq_ns2 / (double)s->count - mean * mean;
    return var > 0.0 ? sqrt(var) : 0.0;
}

void rt_series_print(const rt_series_t *s, FILE *out)
{
    if (s->count == 0u) {
        fprintf(out, "%s [us]: no samples\n", s->name);
        return;
    }
    fprintf(out, "%s [us]: n=%llu min=%.1f mean=%.1f max=%.1f std=%.1f\n", s->name,
            (unsigned long long)s->count, (double)s->min_ns / 1e3, rt_series_mean_ns(s) / 1e3,
            (double)s->max_ns / 1e3, rt_series_std_ns(s) / 1e3);
    if (s->bin_width_ns <= 0) {
        return;
    }
    fprintf(out, "%s histogram [us]:", s->name);
    for (uint32_t i = 0u; i <= RT_STATS_N_BINS; ++i) {
        if (s->bins[i] == 0u) {
            continue;
        }
        const double lo_us = (double)((int64_t)i * s->bin_width_ns) / 1e3;
        if (i == RT_STATS_N_BINS) {
            fprintf(out, " >=%.0f:%llu", lo_us, (unsigned long long)s->bins[i]);
        } else {
            fprintf(out, " %.0f-%.0f:%llu", lo_us, lo_us + (double)s->bin_width_ns / 1e3,
                    (unsigned long long)s->bins[i]);
        }
    }
    fprintf(out, "\n");
    fprintf(out, "%s percentiles [us]: p50=%.0f p99=%.0f p99.9=%.0f max=%.1f\n", s->name,
            (double)rt_series_percentile_ns(s, 0.50) / 1e3,
            (double)rt_series_percentile_ns(s, 0.99) / 1e3,
            (double)rt_series_percentile_ns(s, 0.999) / 1e3, (double)s->max_ns / 1e3);
}

int64_t rt_series_percentile_ns(const rt_series_t *s, double q)
{
    if (s->count == 0u || s->bin_width_ns <= 0) {
        return 0;
    }
    /* nearest rank: the smallest value with at least ceil(q n) samples at or below it */
    uint64_t rank = (uint64_t)ceil(q * (double)s->count);
    rank = rank < 1u ? 1u : rank;
    if (rank >= s->count) {
        return s->max_ns;
    }
    uint64_t seen = 0u;
    for (uint32_t i = 0u; i <= RT_STATS_N_FINE; ++i) {
        seen += s->fine[i];
        if (seen >= rank) {
            const int64_t edge = rt_series_fine_edge_ns(i);
            return edge < s->min_ns ? s->min_ns : edge > s->max_ns ? s->max_ns : edge;
        }
    }
    return s->max_ns;
}

void rt_series_bins_text(const rt_series_t *s, char *buf, size_t size)
{
    size_t used = 0u;
    buf[0] = '\0';
    for (uint32_t i = 0u; i <= RT_STATS_N_BINS && used < size; ++i) {
        const int n = snprintf(buf + used, size - used, "%s%llu", i ? "," : "",
                               (unsigned long long)s->bins[i]);
        used += n > 0 ? (size_t)n : 0u;
    }
}
