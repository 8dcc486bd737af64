"""The loop's timing statistics (target_c/rt_stats.c): percentiles p50/p99/p99.9/max exact to
the microsecond below 1.024 ms, to 1/64 above, with the exact maximum, however far the tail
goes (the coarse histogram ends in an open >= 200 us bin)."""

from __future__ import annotations

import math
import re
import subprocess
from pathlib import Path
from typing import Any

import cffi
import numpy as np
import pytest

from sewt.codegen.build import PINNED_CFLAGS
from sewt.paths import TARGET_C

CDEF = """
typedef struct { int64_t p50_ns; int64_t p99_ns; int64_t p999_ns; int64_t max_ns;
                 uint64_t count; } rt_percentiles_t;
typedef struct { const char *name; uint64_t count; int64_t min_ns; int64_t max_ns;
                 double sum_ns; double sum_sq_ns2; int64_t bin_width_ns;
                 uint64_t bins[%d]; uint64_t fine[%d]; rt_percentiles_t pct; } rt_series_t;
void rt_series_initialize(rt_series_t *s, const char *name, int64_t bin_width_ns);
void rt_series_add(rt_series_t *s, int64_t value_ns);
int64_t rt_series_percentile_ns(const rt_series_t *s, double q);
void rt_series_refresh(rt_series_t *s);
uint32_t rt_series_fine_bin(int64_t value_ns);
int64_t rt_series_fine_edge_ns(uint32_t bin);
"""


def _macro(name: str) -> int:
    text = (TARGET_C / "rt_stats.h").read_text()
    return int(re.search(rf"#define {name} \((\d+)u\)", text)[1])


N_FINE = _macro("RT_STATS_LINEAR_US") + (_macro("RT_STATS_OCTAVES") << _macro("RT_STATS_SUB_BITS"))


@pytest.fixture(scope="module")
def stats(tmp_path_factory: pytest.TempPathFactory) -> tuple[cffi.FFI, Any]:
    out: Path = tmp_path_factory.mktemp("rt_stats") / "librt_stats.so"
    subprocess.run(["cc", *PINNED_CFLAGS, "-fPIC", "-shared", str(TARGET_C / "rt_stats.c"),
                    "-o", str(out), "-lm"], check=True, timeout=120)
    ffi = cffi.FFI()
    ffi.cdef(CDEF % (_macro("RT_STATS_N_BINS") + 1, N_FINE + 1))
    return ffi, ffi.dlopen(str(out))


_NAME: list[Any] = []  # the series keeps a pointer to its name: keep the name alive


def _series(stats: tuple[cffi.FFI, Any], values: np.ndarray) -> Any:
    ffi, lib = stats
    s = ffi.new("rt_series_t *")
    _NAME.append(ffi.new("char[]", b"wake latency"))
    lib.rt_series_initialize(s, _NAME[-1], 10000)
    for v in values:
        lib.rt_series_add(s, int(v))
    return s


def _nearest_rank(values: np.ndarray, q: float) -> int:
    v = np.sort(values)
    return int(v[max(1, math.ceil(q * len(v))) - 1])


def _within_bin(got: int, want: int) -> bool:
    """`got` is the lower edge of `want`'s bin: exact to the us below 1.024 ms."""
    if want < 1_024_000:
        return got == (want // 1000) * 1000 or got == want  # floored to the us (or min/max)
    return got <= want < got * (1 + 1 / 64) + 1000


def test_percentiles_beyond_the_open_bin_are_measured_not_bounded(stats) -> None:
    rng = np.random.default_rng(3)
    base = rng.gamma(4.0, 6000.0, 20_000)  # ~24 us typical wake-up
    tail = rng.uniform(200_000, 5_000_000, 400)  # 2 % beyond the coarse >= 200 us bin
    values = np.concatenate([base, tail]).astype(np.int64)
    rng.shuffle(values)
    s = _series(stats, values)
    _, lib = stats
    for q in (0.5, 0.99, 0.999):
        got, want = lib.rt_series_percentile_ns(s, q), _nearest_rank(values, q)
        assert _within_bin(got, want), (q, got, want)
    assert lib.rt_series_percentile_ns(s, 0.99) > 200_000  # the old answer was ">= 200"
    assert lib.rt_series_percentile_ns(s, 1.0) == values.max()
    lib.rt_series_refresh(s)
    assert s.pct.max_ns == values.max() and s.pct.count == len(values)
    assert s.pct.p999_ns == lib.rt_series_percentile_ns(s, 0.999)


def test_percentiles_are_exact_to_the_microsecond_below_a_millisecond(stats) -> None:
    rng = np.random.default_rng(4)
    values = (rng.integers(5, 900, 5000) * 1000).astype(np.int64)  # whole microseconds
    s = _series(stats, values)
    _, lib = stats
    for q in (0.5, 0.9, 0.99, 0.999):
        assert lib.rt_series_percentile_ns(s, q) == _nearest_rank(values, q)


def test_the_loop_refreshes_the_a2l_percentiles(stats) -> None:
    values = np.full(1024, 30_000, dtype=np.int64)
    s = _series(stats, values)
    assert (s.pct.p50_ns, s.pct.p99_ns, s.pct.max_ns, s.pct.count) == (30_000, 30_000,
                                                                        30_000, 1024)


def test_fine_bins_tile_the_range_without_gaps(stats) -> None:
    _, lib = stats
    edges = [lib.rt_series_fine_edge_ns(b) for b in range(N_FINE + 1)]
    assert edges == sorted(set(edges))
    for b in range(N_FINE):
        assert lib.rt_series_fine_bin(edges[b]) == b
        assert lib.rt_series_fine_bin(edges[b + 1] - 1) == b
    assert lib.rt_series_fine_bin(10**12) == N_FINE  # beyond: bounded by the exact max
    assert lib.rt_series_fine_bin(-5) == 0
