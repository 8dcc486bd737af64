/* generated from template can_daq.h.j2 — do not edit */
/*
 * DAQ CAN decoders: one unpack per message (raw counts out, -EINVAL on a short buffer),
 * per-signal raw range checks, and the per-step reduction the runtime uses: the MEAN of
 * the raw samples received since the previous step, held when none arrived, and a
 * staleness age per message (stale after TIMEOUT_STEPS steps without a frame).
 * Scaling to SI is the daq_map block's job (raw * scale + offset), not this file's.
 * Layout: default; bus load 63.0 % at 1000000 bit/s.
 */
#ifndef SEWT_CAN_DAQ_H
#define SEWT_CAN_DAQ_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "sewt_model.h"

#define SEWT_CAN_DAQ_N_MESSAGES (2u)
#define SEWT_CAN_DAQ_N_CHANNELS (5u)
#define SEWT_CAN_DAQ_BITRATE (1000000u)

/* DAQ_BALANCE: id 0x100, 2 bytes, 3000 Hz, timeout 5 ms */
#define SEWT_CAN_DAQ_BALANCE_FRAME_ID (0x100u)
#define SEWT_CAN_DAQ_BALANCE_IS_EXTENDED (0)
#define SEWT_CAN_DAQ_BALANCE_LENGTH (2u)
#define SEWT_CAN_DAQ_BALANCE_TIMEOUT_STEPS (5u)
#define SEWT_CAN_DAQ_BALANCE_INDEX (0u)

typedef struct {
    int64_t balance_mx; /* raw counts: 16 bit signed little_endian, start bit 0 (balance_mx) */
} sewt_can_daq_balance_t;

int sewt_can_daq_balance_unpack(sewt_can_daq_balance_t *dst, const uint8_t *src, size_t size);
double sewt_can_daq_balance_balance_mx_decode(int64_t raw); /* N*m: raw * 0.0050000000000000001 + 0.0 */
bool sewt_can_daq_balance_balance_mx_is_in_range(int64_t raw); /* -24000..24000 */

/* DAQ_ACC: id 0x101, 8 bytes, 3000 Hz, timeout 5 ms */
#define SEWT_CAN_DAQ_ACC_FRAME_ID (0x101u)
#define SEWT_CAN_DAQ_ACC_IS_EXTENDED (0)
#define SEWT_CAN_DAQ_ACC_LENGTH (8u)
#define SEWT_CAN_DAQ_ACC_TIMEOUT_STEPS (5u)
#define SEWT_CAN_DAQ_ACC_INDEX (1u)

typedef struct {
    int64_t acc1; /* raw counts: 16 bit signed little_endian, start bit 0 (acc1) */
    int64_t acc2; /* raw counts: 16 bit signed little_endian, start bit 16 (acc2) */
    int64_t acc3; /* raw counts: 16 bit signed little_endian, start bit 32 (acc3) */
    int64_t acc4; /* raw counts: 16 bit signed little_endian, start bit 48 (acc4) */
} sewt_can_daq_acc_t;

int sewt_can_daq_acc_unpack(sewt_can_daq_acc_t *dst, const uint8_t *src, size_t size);
double sewt_can_daq_acc_acc1_decode(int64_t raw); /* m/s^2: raw * 0.0050000000000000001 + 0.0 */
bool sewt_can_daq_acc_acc1_is_in_range(int64_t raw); /* -30000..30000 */
double sewt_can_daq_acc_acc2_decode(int64_t raw); /* m/s^2: raw * 0.0050000000000000001 + 0.0 */
bool sewt_can_daq_acc_acc2_is_in_range(int64_t raw); /* -30000..30000 */
double sewt_can_daq_acc_acc3_decode(int64_t raw); /* m/s^2: raw * 0.0050000000000000001 + 0.0 */
bool sewt_can_daq_acc_acc3_is_in_range(int64_t raw); /* -30000..30000 */
double sewt_can_daq_acc_acc4_decode(int64_t raw); /* m/s^2: raw * 0.0050000000000000001 + 0.0 */
bool sewt_can_daq_acc_acc4_is_in_range(int64_t raw); /* -30000..30000 */

/* Reception status of one message over the current step. */
typedef struct {
    uint32_t frames_total; /* frames accepted since start */
    uint32_t frames_step; /* frames accepted since the previous step */
    uint32_t age_steps; /* steps since the last accepted frame */
    uint32_t out_of_range_step; /* samples outside raw_min..raw_max since the previous step */
    bool fresh; /* a frame within the last TIMEOUT_STEPS steps */
    bool out_of_range; /* the step just closed saw an out-of-range sample */
} sewt_can_daq_msg_status_t;

typedef struct {
    sewt_can_daq_msg_status_t msg[SEWT_CAN_DAQ_N_MESSAGES];
    int64_t balance_mx_sum; /* raw counts summed since the previous step */
    double balance_mx_mean; /* raw counts, mean of the last step that had samples */
    int64_t acc1_sum; /* raw counts summed since the previous step */
    double acc1_mean; /* raw counts, mean of the last step that had samples */
    int64_t acc2_sum; /* raw counts summed since the previous step */
    double acc2_mean; /* raw counts, mean of the last step that had samples */
    int64_t acc3_sum; /* raw counts summed since the previous step */
    double acc3_mean; /* raw counts, mean of the last step that had samples */
    int64_t acc4_sum; /* raw counts summed since the previous step */
    double acc4_mean; /* raw counts, mean of the last step that had samples */
    uint32_t unknown_id; /* frames with an id no DAQ message uses */
    uint32_t bad_dlc; /* DAQ frames whose length is not the message's DLC */
    uint32_t out_of_range_total; /* samples outside their raw range */
} sewt_can_daq_rx_t;

void sewt_can_daq_initialize(sewt_can_daq_rx_t *rx);
/* 0, or -ENOENT for an unknown id, -EINVAL for a wrong length; both are counted. */
int sewt_can_daq_receive(sewt_can_daq_rx_t *rx, uint32_t frame_id, bool extended,
                         const uint8_t *data, size_t size);
/* Close a step: means of the samples since the previous step (held if none), ages, flags. */
void sewt_can_daq_step(sewt_can_daq_rx_t *rx);
bool sewt_can_daq_all_fresh(const sewt_can_daq_rx_t *rx);
bool sewt_can_daq_any_out_of_range(const sewt_can_daq_rx_t *rx);
void sewt_can_daq_to_model_in(const sewt_can_daq_rx_t *rx, sewt_model_in_t *in);
const char *sewt_can_daq_message_name(uint32_t index);
/* steps without a frame after which message `index` is stale (0 for no such message) */
uint32_t sewt_can_daq_timeout_steps(uint32_t index);
/* true if every model DAQ input is inside its raw range (used on the held means) */
bool sewt_can_daq_model_in_in_range(const sewt_model_in_t *in);

#endif /* SEWT_CAN_DAQ_H */
