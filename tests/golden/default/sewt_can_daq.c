/* generated from template can_daq.c.j2 — do not edit */
#include "sewt_can_daq.h"

#include <errno.h>

/* ---- DAQ_BALANCE ---- */

int sewt_can_daq_balance_unpack(sewt_can_daq_balance_t *dst, const uint8_t *src, size_t size)
{
    if (size < SEWT_CAN_DAQ_BALANCE_LENGTH) {
        return -EINVAL;
    }
    uint64_t word_le = 0u; /* byte 0 least significant: Intel signals */
    word_le |= (uint64_t)src[0] << 0;
    word_le |= (uint64_t)src[1] << 8;
    uint64_t field;
    field = (word_le >> 0) & 0xFFFFu;
    if ((field & 0x8000u) != 0u) {
        dst->balance_mx = (int64_t)field - (int64_t)0x10000;
    } else {
        dst->balance_mx = (int64_t)field;
    }
    return 0;
}

double sewt_can_daq_balance_balance_mx_decode(int64_t raw)
{
    double value = (double)raw * 0.0050000000000000001;
    return value + 0.0;
}

bool sewt_can_daq_balance_balance_mx_is_in_range(int64_t raw)
{
    return raw >= -24000LL && raw <= 24000LL;
}

/* ---- DAQ_ACC ---- */

int sewt_can_daq_acc_unpack(sewt_can_daq_acc_t *dst, const uint8_t *src, size_t size)
{
    if (size < SEWT_CAN_DAQ_ACC_LENGTH) {
        return -EINVAL;
    }
    uint64_t word_le = 0u; /* byte 0 least significant: Intel signals */
    word_le |= (uint64_t)src[0] << 0;
    word_le |= (uint64_t)src[1] << 8;
    word_le |= (uint64_t)src[2] << 16;
    word_le |= (uint64_t)src[3] << 24;
    word_le |= (uint64_t)src[4] << 32;
    word_le |= (uint64_t)src[5] << 40;
    word_le |= (uint64_t)src[6] << 48;
    word_le |= (uint64_t)src[7] << 56;
    uint64_t field;
    field = (word_le >> 0) & 0xFFFFu;
    if ((field & 0x8000u) != 0u) {
        dst->acc1 = (int64_t)field - (int64_t)0x10000;
    } else {
        dst->acc1 = (int64_t)field;
    }
    field = (word_le >> 16) & 0xFFFFu;
    if ((field & 0x8000u) != 0u) {
        dst->acc2 = (int64_t)field - (int64_t)0x10000;
    } else {
        dst->acc2 = (int64_t)field;
    }
    field = (word_le >> 32) & 0xFFFFu;
    if ((field & 0x8000u) != 0u) {
        dst->acc3 = (int64_t)field - (int64_t)0x10000;
    } else {
        dst->acc3 = (int64_t)field;
    }
    field = (word_le >> 48) & 0xFFFFu;
    if ((field & 0x8000u) != 0u) {
        dst->acc4 = (int64_t)field - (int64_t)0x10000;
    } else {
        dst->acc4 = (int64_t)field;
    }
    return 0;
}

double sewt_can_daq_acc_acc1_decode(int64_t raw)
{
    double value = (double)raw * 0.0050000000000000001;
    return value + 0.0;
}

bool sewt_can_daq_acc_acc1_is_in_range(int64_t raw)
{
    return raw >= -30000LL && raw <= 30000LL;
}

double sewt_can_daq_acc_acc2_decode(int64_t raw)
{
    double value = (double)raw * 0.0050000000000000001;
    return value + 0.0;
}

bool sewt_can_daq_acc_acc2_is_in_range(int64_t raw)
{
    return raw >= -30000LL && raw <= 30000LL;
}

double sewt_can_daq_acc_acc3_decode(int64_t raw)
{
    double value = (double)raw * 0.0050000000000000001;
    return value + 0.0;
}

bool sewt_can_daq_acc_acc3_is_in_range(int64_t raw)
{
    return raw >= -30000LL && raw <= 30000LL;
}

double sewt_can_daq_acc_acc4_decode(int64_t raw)
{
    double value = (double)raw * 0.0050000000000000001;
    return value + 0.0;
}

bool sewt_can_daq_acc_acc4_is_in_range(int64_t raw)
{
    return raw >= -30000LL && raw <= 30000LL;
}

/* ---- reception and the per-step reduction ---- */

static const char *const message_names[SEWT_CAN_DAQ_N_MESSAGES] = {
    "DAQ_BALANCE",
    "DAQ_ACC",
};

static const uint32_t timeout_steps[SEWT_CAN_DAQ_N_MESSAGES] = {
    SEWT_CAN_DAQ_BALANCE_TIMEOUT_STEPS,
    SEWT_CAN_DAQ_ACC_TIMEOUT_STEPS,
};

void sewt_can_daq_initialize(sewt_can_daq_rx_t *rx)
{
    const sewt_can_daq_rx_t zero = {0};
    *rx = zero;
    for (uint32_t i = 0u; i < SEWT_CAN_DAQ_N_MESSAGES; ++i) {
        /* stale until the first frame: nothing has been heard yet */
        rx->msg[i].age_steps = timeout_steps[i];
    }
}

static void accept_daq_balance(sewt_can_daq_rx_t *rx, const sewt_can_daq_balance_t *frame)
{
    sewt_can_daq_msg_status_t *st = &rx->msg[SEWT_CAN_DAQ_BALANCE_INDEX];
    rx->balance_mx_sum += frame->balance_mx;
    if (!sewt_can_daq_balance_balance_mx_is_in_range(frame->balance_mx)) {
        st->out_of_range_step++;
        rx->out_of_range_total++;
    }
    st->frames_step++;
    st->frames_total++;
}

static void accept_daq_acc(sewt_can_daq_rx_t *rx, const sewt_can_daq_acc_t *frame)
{
    sewt_can_daq_msg_status_t *st = &rx->msg[SEWT_CAN_DAQ_ACC_INDEX];
    rx->acc1_sum += frame->acc1;
    if (!sewt_can_daq_acc_acc1_is_in_range(frame->acc1)) {
        st->out_of_range_step++;
        rx->out_of_range_total++;
    }
    rx->acc2_sum += frame->acc2;
    if (!sewt_can_daq_acc_acc2_is_in_range(frame->acc2)) {
        st->out_of_range_step++;
        rx->out_of_range_total++;
    }
    rx->acc3_sum += frame->acc3;
    if (!sewt_can_daq_acc_acc3_is_in_range(frame->acc3)) {
        st->out_of_range_step++;
        rx->out_of_range_total++;
    }
    rx->acc4_sum += frame->acc4;
    if (!sewt_can_daq_acc_acc4_is_in_range(frame->acc4)) {
        st->out_of_range_step++;
        rx->out_of_range_total++;
    }
    st->frames_step++;
    st->frames_total++;
}

int sewt_can_daq_receive(sewt_can_daq_rx_t *rx, uint32_t frame_id, bool extended,
                         const uint8_t *data, size_t size)
{
    if (frame_id == SEWT_CAN_DAQ_BALANCE_FRAME_ID && extended == (SEWT_CAN_DAQ_BALANCE_IS_EXTENDED != 0)) {
        sewt_can_daq_balance_t frame;
        /* a DAQ sends fixed-length frames: any other length is another layout, not data */
        if (size != SEWT_CAN_DAQ_BALANCE_LENGTH || sewt_can_daq_balance_unpack(&frame, data, size) != 0) {
            rx->bad_dlc++;
            return -EINVAL;
        }
        accept_daq_balance(rx, &frame);
        return 0;
    }
    if (frame_id == SEWT_CAN_DAQ_ACC_FRAME_ID && extended == (SEWT_CAN_DAQ_ACC_IS_EXTENDED != 0)) {
        sewt_can_daq_acc_t frame;
        /* a DAQ sends fixed-length frames: any other length is another layout, not data */
        if (size != SEWT_CAN_DAQ_ACC_LENGTH || sewt_can_daq_acc_unpack(&frame, data, size) != 0) {
            rx->bad_dlc++;
            return -EINVAL;
        }
        accept_daq_acc(rx, &frame);
        return 0;
    }
    rx->unknown_id++;
    return -ENOENT;
}

static void age_message(sewt_can_daq_msg_status_t *st, uint32_t timeout)
{
    if (st->frames_step > 0u) {
        st->age_steps = 0u;
    } else if (st->age_steps < UINT32_MAX) {
        st->age_steps++;
    }
    st->fresh = st->age_steps < timeout;
    st->out_of_range = st->out_of_range_step > 0u;
    st->out_of_range_step = 0u;
}

void sewt_can_daq_step(sewt_can_daq_rx_t *rx)
{
    if (rx->msg[SEWT_CAN_DAQ_BALANCE_INDEX].frames_step > 0u) {
        const double n = (double)rx->msg[SEWT_CAN_DAQ_BALANCE_INDEX].frames_step;
        rx->balance_mx_mean = (double)rx->balance_mx_sum / n;
        rx->balance_mx_sum = 0;
    }
    if (rx->msg[SEWT_CAN_DAQ_ACC_INDEX].frames_step > 0u) {
        const double n = (double)rx->msg[SEWT_CAN_DAQ_ACC_INDEX].frames_step;
        rx->acc1_mean = (double)rx->acc1_sum / n;
        rx->acc1_sum = 0;
        rx->acc2_mean = (double)rx->acc2_sum / n;
        rx->acc2_sum = 0;
        rx->acc3_mean = (double)rx->acc3_sum / n;
        rx->acc3_sum = 0;
        rx->acc4_mean = (double)rx->acc4_sum / n;
        rx->acc4_sum = 0;
    }
    for (uint32_t i = 0u; i < SEWT_CAN_DAQ_N_MESSAGES; ++i) {
        age_message(&rx->msg[i], timeout_steps[i]);
        rx->msg[i].frames_step = 0u;
    }
}

bool sewt_can_daq_all_fresh(const sewt_can_daq_rx_t *rx)
{
    for (uint32_t i = 0u; i < SEWT_CAN_DAQ_N_MESSAGES; ++i) {
        if (!rx->msg[i].fresh) {
            return false;
        }
    }
    return true;
}

bool sewt_can_daq_any_out_of_range(const sewt_can_daq_rx_t *rx)
{
    for (uint32_t i = 0u; i < SEWT_CAN_DAQ_N_MESSAGES; ++i) {
        if (rx->msg[i].out_of_range) {
            return true;
        }
    }
    return false;
}

void sewt_can_daq_to_model_in(const sewt_can_daq_rx_t *rx, sewt_model_in_t *in)
{
    in->balance_mx_raw = rx->balance_mx_mean;
    in->acc1_raw = rx->acc1_mean;
    in->acc2_raw = rx->acc2_mean;
    in->acc3_raw = rx->acc3_mean;
    in->acc4_raw = rx->acc4_mean;
}

bool sewt_can_daq_model_in_in_range(const sewt_model_in_t *in)
{
    if (!(in->balance_mx_raw >= -24000.0 && in->balance_mx_raw <= 24000.0)) {
        return false;
    }
    if (!(in->acc1_raw >= -30000.0 && in->acc1_raw <= 30000.0)) {
        return false;
    }
    if (!(in->acc2_raw >= -30000.0 && in->acc2_raw <= 30000.0)) {
        return false;
    }
    if (!(in->acc3_raw >= -30000.0 && in->acc3_raw <= 30000.0)) {
        return false;
    }
    if (!(in->acc4_raw >= -30000.0 && in->acc4_raw <= 30000.0)) {
        return false;
    }
    return true;
}

const char *sewt_can_daq_message_name(uint32_t index)
{
    return index < SEWT_CAN_DAQ_N_MESSAGES ? message_names[index] : "?";
}

uint32_t sewt_can_daq_timeout_steps(uint32_t index)
{
    return index < SEWT_CAN_DAQ_N_MESSAGES ? timeout_steps[index] : 0u;
}
