/* The cannelloni UDP wire format (version 2), so the DAQ can come over Ethernet and be
 * bridged to a real bus by cannelloni itself:
 *
 *   header:  version u8 (=2) | op_code u8 (0 = DATA) | seq_no u8 | count u16 BE
 *   frame:   can_id u32 BE (bit 31 EFF, bit 30 RTR, bit 29 ERR) | len u8 (bit 7: FD,
 *            then a flags byte) | data[len]
 *
 * A datagram is checked whole before any frame is delivered: a truncated or inconsistent
 * one is counted and dropped, never half-used. */
#ifndef CANNELLONI_H
#define CANNELLONI_H

#include <stddef.h>
#include <stdint.h>

#include "can_frame.h"

#define CANNELLONI_VERSION (2u)
#define CANNELLONI_OP_DATA (0u)
#define CANNELLONI_HEADER_SIZE (5u)
#define CANNELLONI_EFF_FLAG (0x80000000u)
#define CANNELLONI_RTR_FLAG (0x40000000u)
#define CANNELLONI_ERR_FLAG (0x20000000u)
#define CANNELLONI_FD_LEN_FLAG (0x80u)

typedef struct {
    uint64_t datagrams; /* well-formed datagrams */
    uint64_t frames; /* frames delivered */
    uint64_t short_datagrams; /* shorter than the header */
    uint64_t bad_headers; /* wrong version or op code */
    uint64_t truncated; /* count or lengths run past the datagram, or bytes left over */
    uint64_t error_frames; /* ERR flag set: skipped */
} cannelloni_counters_t;

/* Parse one datagram; deliver its frames to `sink`. Returns frames delivered, or -1. */
int cannelloni_parse(const uint8_t *buf, size_t size, can_frame_sink_t sink, void *ctx,
                     cannelloni_counters_t *counters);
/* Encode frames into `buf`; returns bytes used, or 0 if they do not fit. */
size_t cannelloni_encode(const can_frame_t *frames, uint16_t count, uint8_t seq, uint8_t *buf,
                         size_t size);

#endif /* CANNELLONI_H */
