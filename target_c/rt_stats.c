#include "rt_stats.h"

#include <math.h>

void rt_series_initialize(rt_series_t *s, const char *name, int64_t bin_width_ns)
{
    const rt_series_t zero = {0};
    *s = zero;
    s->name = name;
    s->bin_width_ns = bin_width_ns;
    s->min_ns = INT64_MAX;
    s->max_ns = INT64_MIN;
}

static void add_to_histogram(rt_series_t *s, int64_t value_ns)
{
    if (s->bin_width_ns <= 0) {
        return;
    }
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
}

int64_t rt_series_percentile_ns(const rt_series_t *s, double q)
{
    if (s->count == 0u || s->bin_width_ns <= 0) {
        return 0;
    }
    const double need = q * (double)s->count;
    uint64_t seen = 0u;
    for (uint32_t i = 0u; i < RT_STATS_N_BINS; ++i) {
        seen += s->bins[i];
        if ((double)seen >= need) {
            return (int64_t)(i + 1u) * s->bin_width_ns; /* the bin's upper edge */
        }
    }
    return s->max_ns; /* beyond the histogram: the maximum bounds it */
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
