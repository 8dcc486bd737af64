/* One classic or FD CAN frame as the HALs deliver it. */
#ifndef CAN_FRAME_H
#define CAN_FRAME_H

#include <stdbool.h>
#include <stdint.h>

#define CAN_FRAME_MAX_DATA (64u)

typedef struct {
    uint32_t id; /* 11 or 29 bits, no flags */
    bool extended;
    bool rtr;
    bool fd;
    uint8_t len; /* data bytes */
    uint8_t data[CAN_FRAME_MAX_DATA];
} can_frame_t;

typedef void (*can_frame_sink_t)(void *ctx, const can_frame_t *frame);

#endif /* CAN_FRAME_H */
