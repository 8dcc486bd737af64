/* Identification (GET_ID) and the calibration page model (GET_CAL_PAGE, SET_CAL_PAGE).
 *
 * GET_ID lets a master check that it attached to the build its A2L describes: type 5
 * (EPK) sets the MTA to the EPK string and answers its length, so the master UPLOADs the
 * very bytes at the A2L's ADDR_EPK; type 0 (ASCII text) answers the EPK in the response;
 * type 1 the A2L's file name without path and extension.
 *
 * Calibration pages: this slave has one logical segment (every calibration shadow) with
 * one page, 0, which is both the working and the reference page. Writes land in the
 * shadow and are committed at a step boundary (xcp_slave.c); there is no second page to
 * switch to. GET_CAL_PAGE answers page 0; SET_CAL_PAGE accepts page 0 only. Both are
 * CAL/PAG commands: locked until seed & key, like every write. */
#include "xcp_internal.h"

#include <stdint.h>
#include <string.h>

#define ID_HEADER_BYTES 8u /* FF mode reserved[2] length:u32 */
#define ID_INLINE_MAX (XCP_MAX_CTO - ID_HEADER_BYTES)
#define NAME_MAX_BYTES 256u /* longest identification string looked at */
#define ONLY_SEGMENT 0u
#define ONLY_PAGE 0u

/* Bounded strlen (C99 has no strnlen): a string longer than `max` counts as `max + 1`. */
static uint32_t bounded_length(const char *s, uint32_t max)
{
    uint32_t n = 0u;
    if (s == NULL) {
        return 0u;
    }
    while (n <= max && s[n] != '\0') {
        ++n;
    }
    return n;
}

int xcp_ident_register(xcp_slave_t *x)
{
    const uint32_t n = bounded_length(x->cfg.epk, NAME_MAX_BYTES);
    if (x->cfg.epk == NULL) {
        return 0;
    }
    if (n > ID_INLINE_MAX) {
        return -1; /* type 0 could not answer it in one response */
    }
    return xcp_add_region(x, x->cfg.epk, n + 1u); /* the NUL too: the A2L checks it */
}

static void answer_id(xcp_slave_t *x, uint8_t mode, const char *text, uint32_t n)
{
    uint8_t *r = x->res;
    r[1] = mode;
    r[2] = 0u;
    r[3] = 0u;
    xcp_put_u32(&r[4], n);
    if ((mode & XCP_ID_MODE_IN_RESPONSE) != 0u && n > 0u) {
        memcpy(&r[ID_HEADER_BYTES], text, n);
    } else {
        n = 0u;
    }
    xcp_send_res(x, (uint16_t)(ID_HEADER_BYTES + n));
}

void xcp_cmd_get_id(xcp_slave_t *x, const uint8_t *p)
{
    const uint32_t epk_n = bounded_length(x->cfg.epk, NAME_MAX_BYTES);
    const uint32_t name_n = bounded_length(x->cfg.a2l_name, NAME_MAX_BYTES);
    switch (p[1]) {
    case XCP_ID_ASCII:
        answer_id(x, XCP_ID_MODE_IN_RESPONSE, x->cfg.epk, epk_n);
        break;
    case XCP_ID_ASAM_MC2:
        answer_id(x, XCP_ID_MODE_IN_RESPONSE, x->cfg.a2l_name,
                  name_n <= ID_INLINE_MAX ? name_n : 0u);
        break;
    case XCP_ID_EPK:
        if (x->cfg.epk != NULL) {
            /* fits 32 bits: xcp_ident_register refused the EPK otherwise */
            x->mta = (uint32_t)(uintptr_t)x->cfg.epk;
        }
        answer_id(x, 0u, NULL, epk_n); /* the master UPLOADs epk_n bytes from the MTA */
        break;
    default:
        answer_id(x, XCP_ID_MODE_IN_RESPONSE, NULL, 0u); /* not available: length 0 */
        break;
    }
}

static int cal_page_locked(xcp_slave_t *x)
{
    if ((x->protection & XCP_RES_CAL_PAG) != 0u) {
        xcp_send_err(x, XCP_ERR_ACCESS_LOCKED);
        return 1;
    }
    return 0;
}

void xcp_cmd_get_cal_page(xcp_slave_t *x, const uint8_t *p)
{
    uint8_t *r = x->res;
    if (cal_page_locked(x)) {
        return;
    }
    if (p[1] != XCP_CAL_PAGE_ECU && p[1] != XCP_CAL_PAGE_XCP) {
        xcp_send_err(x, XCP_ERR_MODE_NOT_VALID);
        return;
    }
    if (p[2] != ONLY_SEGMENT) {
        xcp_send_err(x, XCP_ERR_SEGMENT_NOT_VALID);
        return;
    }
    r[1] = 0u;
    r[2] = 0u;
    r[3] = ONLY_PAGE;
    xcp_send_res(x, 4u);
}

void xcp_cmd_set_cal_page(xcp_slave_t *x, const uint8_t *p)
{
    const uint8_t mode = p[1];
    const uint8_t known = XCP_CAL_PAGE_ECU | XCP_CAL_PAGE_XCP | XCP_CAL_PAGE_ALL;
    if (cal_page_locked(x)) {
        return;
    }
    if ((mode & (XCP_CAL_PAGE_ECU | XCP_CAL_PAGE_XCP)) == 0u || (mode & ~known) != 0u) {
        xcp_send_err(x, XCP_ERR_MODE_NOT_VALID);
        return;
    }
    if ((mode & XCP_CAL_PAGE_ALL) == 0u && p[2] != ONLY_SEGMENT) {
        xcp_send_err(x, XCP_ERR_SEGMENT_NOT_VALID);
        return;
    }
    if (p[3] != ONLY_PAGE) {
        xcp_send_err(x, XCP_ERR_PAGE_NOT_VALID);
        return;
    }
    xcp_send_res(x, 1u); /* already on page 0: nothing to switch */
}
