/*
 * Decode cost per DAQ frame: the generated sewt decoder (sewt_can_daq_receive: dispatch on
 * id, DLC check, unpack, raw range check, accumulate for the step mean) against cantools'
 * generate_c_source for the same DBC (dispatch, unpack, per-signal is_in_range and decode
 * to SI), over the same pseudo-random frames. Both are separate translation units built with
 * the pinned flags, no LTO. Prints: sewt_ns cantools_ns cantools_unpack_only_ns checksum.
 *
 * usage: decode_bench FRAMES REPEATS
 */
#define _POSIX_C_SOURCE 200809L
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "sewt_can_daq.h"
#include "sewt_daq.h"

typedef struct {
    uint32_t id;
    uint8_t len;
    uint8_t data[8];
} frame_t;

static double now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e9 + (double)ts.tv_nsec;
}

static uint32_t lcg(uint32_t *s)
{
    *s = *s * 1664525u + 1013904223u;
    return *s >> 8;
}

static double cantools_frame(const frame_t *f, int decode)
{
    double acc = 0.0;
    if (f->id == SEWT_DAQ_DAQ_BALANCE_FRAME_ID) {
        struct sewt_daq_daq_balance_t m;
        if (sewt_daq_daq_balance_unpack(&m, f->data, f->len) != 0) {
            return -1.0;
        }
        if (!decode) {
            return (double)m.balance_mx;
        }
        if (sewt_daq_daq_balance_balance_mx_is_in_range(m.balance_mx)) {
            acc += sewt_daq_daq_balance_balance_mx_decode(m.balance_mx);
        }
    } else if (f->id == SEWT_DAQ_DAQ_ACC_FRAME_ID) {
        struct sewt_daq_daq_acc_t m;
        if (sewt_daq_daq_acc_unpack(&m, f->data, f->len) != 0) {
            return -1.0;
        }
        if (!decode) {
            return (double)m.acc1 + m.acc2 + m.acc3 + m.acc4;
        }
        if (sewt_daq_daq_acc_acc1_is_in_range(m.acc1)) {
            acc += sewt_daq_daq_acc_acc1_decode(m.acc1);
        }
        if (sewt_daq_daq_acc_acc2_is_in_range(m.acc2)) {
            acc += sewt_daq_daq_acc_acc2_decode(m.acc2);
        }
        if (sewt_daq_daq_acc_acc3_is_in_range(m.acc3)) {
            acc += sewt_daq_daq_acc_acc3_decode(m.acc3);
        }
        if (sewt_daq_daq_acc_acc4_is_in_range(m.acc4)) {
            acc += sewt_daq_daq_acc_acc4_decode(m.acc4);
        }
    }
    return acc;
}

int main(int argc, char **argv)
{
    static sewt_can_daq_rx_t rx;
    long n, repeats, r, k;
    uint32_t seed = 12345u;
    double t0, t_sewt, t_ct, t_unpack, best_sewt = 1e300, best_ct = 1e300, best_unpack = 1e300;
    double checksum = 0.0;
    if (argc != 3 || (n = atol(argv[1])) <= 0 || (repeats = atol(argv[2])) <= 0) {
        fprintf(stderr, "usage: %s FRAMES REPEATS\n", argv[0]);
        return 2;
    }
    frame_t *frames = malloc((size_t)n * sizeof *frames);
    if (frames == NULL) {
        return 1;
    }
    for (k = 0; k < n; ++k) {
        frames[k].id = (k % 2 == 0) ? SEWT_CAN_DAQ_BALANCE_FRAME_ID : SEWT_CAN_DAQ_ACC_FRAME_ID;
        frames[k].len = (uint8_t)((k % 2 == 0) ? SEWT_CAN_DAQ_BALANCE_LENGTH : SEWT_CAN_DAQ_ACC_LENGTH);
        for (int b = 0; b < 8; ++b) {
            frames[k].data[b] = (uint8_t)lcg(&seed);
        }
    }
    sewt_can_daq_initialize(&rx);
    for (int trial = 0; trial < 5; ++trial) {
        t0 = now_ns();
        for (r = 0; r < repeats; ++r) {
            for (k = 0; k < n; ++k) {
                checksum += (double)sewt_can_daq_receive(&rx, frames[k].id, false, frames[k].data,
                                                         frames[k].len);
            }
            sewt_can_daq_step(&rx); /* close a "step" so the sums stay bounded */
        }
        t_sewt = (now_ns() - t0) / ((double)n * (double)repeats);
        checksum += rx.balance_mx_mean;
        t0 = now_ns();
        for (r = 0; r < repeats; ++r) {
            for (k = 0; k < n; ++k) {
                checksum += cantools_frame(&frames[k], 1);
            }
        }
        t_ct = (now_ns() - t0) / ((double)n * (double)repeats);
        t0 = now_ns();
        for (r = 0; r < repeats; ++r) {
            for (k = 0; k < n; ++k) {
                checksum += cantools_frame(&frames[k], 0);
            }
        }
        t_unpack = (now_ns() - t0) / ((double)n * (double)repeats);
        best_sewt = t_sewt < best_sewt ? t_sewt : best_sewt;
        best_ct = t_ct < best_ct ? t_ct : best_ct;
        best_unpack = t_unpack < best_unpack ? t_unpack : best_unpack;
    }
    printf("%.3f %.3f %.3f %g\n", best_sewt, best_ct, best_unpack, checksum);
    free(frames);
    return 0;
}
