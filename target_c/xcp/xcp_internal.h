/* Internal to the XCP slave: response helpers and the handlers split across the .c files.
 * Not for the runtime; it includes xcp_slave.h only. */
#ifndef XCP_INTERNAL_H
#define XCP_INTERNAL_H

#include "xcp_protocol.h"
#include "xcp_slave.h"

/* Little-endian field access: XCP on this target is Intel byte order (CONNECT says so). */
static inline uint16_t xcp_get_u16(const uint8_t *p)
{
    return (uint16_t)(p[0] | (p[1] << 8));
}

static inline uint32_t xcp_get_u32(const uint8_t *p)
{
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) |
           ((uint32_t)p[3] << 24);
}

static inline void xcp_put_u16(uint8_t *p, uint16_t v)
{
    p[0] = (uint8_t)v;
    p[1] = (uint8_t)(v >> 8);
}

static inline void xcp_put_u32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)v;
    p[1] = (uint8_t)(v >> 8);
    p[2] = (uint8_t)(v >> 16);
    p[3] = (uint8_t)(v >> 24);
}

/* Resources locked at the start of every session until seed & key: calibration (every write)
 * and DAQ (configuring and starting lists; the read-only DAQ info commands stay open, see
 * xcp_daq.c). */
#define XCP_PROTECTED_RESOURCES (XCP_RES_CAL_PAG | XCP_RES_DAQ)

/* Send x->res[0..size) as a positive response (res[0] is set to 0xFF here). While an
 * authenticated command is answered (x->tag_answers), RES and ERR carry its tag. */
void xcp_send_res(xcp_slave_t *x, uint16_t size);
void xcp_send_err(xcp_slave_t *x, uint8_t code);
/* Appends the answer tag to x->res[0..size) (xcp_auth.c); the new size. */
uint16_t xcp_tag_answer(xcp_slave_t *x, uint16_t size);
/* UPLOAD/SHORT_UPLOAD/AUTH_UPLOAD: n bytes from addr, answered (RES or ERR). */
void xcp_upload_from(xcp_slave_t *x, uint32_t addr, uint32_t n);

/* Readable bytes at XCP address [addr, addr+size), or NULL if any byte is outside the
 * registered regions and calibration shadows. */
const uint8_t *xcp_resolve_read(const xcp_slave_t *x, uint32_t addr, uint32_t size);

/* Session and calibration helpers shared with xcp_auth.c. */
void xcp_end_session(xcp_slave_t *x);       /* silently: the master asked for it */
void xcp_terminate_session(xcp_slave_t *x); /* EV_SESSION_TERMINATED to the master first */
/* Bounded write into a calibration shadow, answered (RES or ERR) and counted. */
void xcp_download_to(xcp_slave_t *x, uint32_t addr, const uint8_t *data, uint32_t n);
int xcp_unlock_blocked(xcp_slave_t *x); /* 1 (ERR sent) while in the unlock back-off */
void xcp_count_unlock_failure(xcp_slave_t *x);
/* USER_CMD (xcp_auth.c): authenticated download, heartbeat, disconnect; DISARM, HELLO. */
void xcp_user_command(xcp_slave_t *x, const uint8_t *p, size_t size);

/* Identification and calibration pages (xcp_ident.c): GET_ID, GET_CAL_PAGE, SET_CAL_PAGE.
 * `p` has at least the command's minimum length. */
int xcp_ident_register(xcp_slave_t *x); /* the EPK as a readable region; 0 on success */
void xcp_cmd_get_id(xcp_slave_t *x, const uint8_t *p);
void xcp_cmd_get_cal_page(xcp_slave_t *x, const uint8_t *p);
void xcp_cmd_set_cal_page(xcp_slave_t *x, const uint8_t *p);

/* DAQ command handlers (xcp_daq.c); `p` has at least the command's minimum length. */
void xcp_daq_handle(xcp_slave_t *x, const uint8_t *p, size_t size);
void xcp_daq_free(xcp_slave_t *x);
int xcp_daq_any_running(const xcp_slave_t *x);

#endif /* XCP_INTERNAL_H */
