/*
 * Fuzz target: one UDP datagram through the cannelloni parser and every frame it delivers
 * through the generated DAQ decoder, then a step close. Anything a network peer can send
 * must be counted and dropped or decoded, never crash, never read past the datagram.
 *
 * Built with libFuzzer (clang -fsanitize=fuzzer,address,undefined) or AFL++; see fuzz/run.
 */
#include <stdint.h>
#include <stdlib.h>

#include "cannelloni.h"
#include "sewt_can_daq.h"

typedef struct {
    sewt_can_daq_rx_t rx;
    int frames;
} fuzz_ctx_t;

static void deliver(void *ctx, const can_frame_t *frame)
{
    fuzz_ctx_t *f = ctx;
    if (frame->len > CAN_FRAME_MAX_DATA) {
        abort(); /* the parser promised a bounded length */
    }
    (void)sewt_can_daq_receive(&f->rx, frame->id, frame->extended, frame->data, frame->len);
    f->frames++;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static fuzz_ctx_t ctx;
    cannelloni_counters_t counters = {0};
    sewt_model_in_t in;
    sewt_can_daq_initialize(&ctx.rx);
    ctx.frames = 0;
    const int n = cannelloni_parse(data, size, deliver, &ctx, &counters);
    if ((n < 0 && ctx.frames != 0) || (n >= 0 && n != ctx.frames)) {
        abort(); /* a rejected datagram must deliver nothing; an accepted one all it counts */
    }
    const uint64_t verdicts = counters.datagrams + counters.short_datagrams
                              + counters.bad_headers + counters.truncated;
    if (verdicts != 1u) {
        abort(); /* every datagram gets exactly one verdict */
    }
    sewt_can_daq_step(&ctx.rx);
    sewt_can_daq_to_model_in(&ctx.rx, &in);
    (void)sewt_can_daq_model_in_in_range(&in);
    return 0;
}
