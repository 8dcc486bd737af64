/* Dynamic DAQ lists (XCP 1.x): allocation, configuration, event sampling.
 *
 * Lists, ODTs and entries come from fixed pools, handed out in the order the standard
 * prescribes (FREE_DAQ, ALLOC_DAQ, ALLOC_ODT..., ALLOC_ODT_ENTRY...). Identification is
 * by absolute ODT number, so an ODT's PID is its index in the pool. Every entry's source
 * address was checked against the readable regions when it was written (WRITE_DAQ); the
 * event only copies from those checked pointers. The first ODT of a sample carries a 4-byte
 * timestamp in microseconds.
 *
 * The size invariant: every ODT fits in one DTO (its PID, the first ODT's timestamp, its
 * entries: odt_wire_size <= XCP_MAX_DTO). Entries start empty (ALLOC_ODT_ENTRY), WRITE_DAQ
 * refuses a write that would break it, and a list that is selected or running cannot be
 * written or allocated into (ERR_DAQ_ACTIVE); SET_DAQ_LIST_MODE changes no size. Select,
 * start and SYNCH check it again (list_startable) before a list runs, and send_odt bounds its
 * copy by the buffer whatever the list says: a DTO that would not fit is dropped, never
 * written past x->dto. */
#include "xcp_internal.h"

#include <string.h>

#define DAQ_PROPERTIES 0x13u       /* dynamic, prescaler, timestamps; no overload signal */
#define DAQ_KEY_BYTE 0x00u         /* absolute ODT number, one address extension */
#define TIMESTAMP_BYTES 4u
#define TIMESTAMP_MODE 0x3Cu       /* 4 bytes, fixed (always present), unit 1 us */
#define TIMESTAMP_TICKS 1u
#define EVENT_PROPERTIES_DAQ 0x04u
#define ENTRY_NO_BIT 0xFFu

static void reply_ok(xcp_slave_t *x)
{
    xcp_send_res(x, 1u);
}

int xcp_daq_any_running(const xcp_slave_t *x)
{
    for (uint16_t i = 0u; i < x->n_daq; ++i) {
        if (x->daq[i].running) {
            return 1;
        }
    }
    return 0;
}

void xcp_daq_free(xcp_slave_t *x)
{
    memset(x->daq, 0, sizeof x->daq);
    /* the ODTs too: a second allocation must find them empty (else ERR_SEQUENCE) */
    memset(x->odt, 0, sizeof x->odt);
    memset(x->entry, 0, sizeof x->entry);
    x->n_daq = x->n_odt = x->n_entry = 0u;
    x->ptr_valid = 0u;
    x->daq_state = XCP_DAQ_FREED;
}

/* A selected or running list is frozen: the invariant was checked when it was selected or
 * started, and nothing may change it until it is stopped (or the lists are freed). */
static int list_frozen(const xcp_daq_list_t *l)
{
    return l->running || l->selected;
}

/* Bytes one ODT puts on the wire: PID, timestamp in the first ODT, entries. */
static uint32_t odt_wire_size(const xcp_slave_t *x, const xcp_odt_t *odt, int first)
{
    uint32_t n = 1u + (first ? TIMESTAMP_BYTES : 0u);
    for (uint16_t e = 0u; e < odt->n_entries; ++e) {
        n += x->entry[odt->first_entry + e].size;
    }
    return n;
}

/* The list may run: it has ODTs, an event, and every ODT fits in one DTO. */
static int list_startable(const xcp_slave_t *x, const xcp_daq_list_t *l)
{
    if (l->n_odts == 0u || l->event >= x->n_events) {
        return 0;
    }
    for (uint16_t k = 0u; k < l->n_odts; ++k) {
        if (odt_wire_size(x, &x->odt[l->first_odt + k], k == 0u) > XCP_MAX_DTO) {
            return 0;
        }
    }
    return 1;
}

/* ---- allocation --------------------------------------------------------------------- */

static void cmd_alloc_daq(xcp_slave_t *x, const uint8_t *p)
{
    const uint16_t count = xcp_get_u16(&p[2]);
    if (x->daq_state != XCP_DAQ_FREED) {
        xcp_send_err(x, XCP_ERR_SEQUENCE);
    } else if (count > XCP_MAX_DAQ_LISTS) {
        xcp_send_err(x, XCP_ERR_MEMORY_OVERFLOW);
    } else {
        x->n_daq = count;
        x->daq_state = XCP_DAQ_LISTS_ALLOCATED;
        for (uint16_t i = 0u; i < count; ++i) {
            x->daq[i].prescaler = 1u;
        }
        reply_ok(x);
    }
}

static void cmd_alloc_odt(xcp_slave_t *x, const uint8_t *p)
{
    const uint16_t list = xcp_get_u16(&p[2]);
    const uint8_t count = p[4];
    if (x->daq_state != XCP_DAQ_LISTS_ALLOCATED && x->daq_state != XCP_DAQ_ODTS_ALLOCATED) {
        xcp_send_err(x, XCP_ERR_SEQUENCE);
    } else if (list >= x->n_daq) {
        xcp_send_err(x, XCP_ERR_OUT_OF_RANGE);
    } else if (x->daq[list].n_odts != 0u) {
        xcp_send_err(x, XCP_ERR_SEQUENCE); /* one allocation per list keeps its ODTs contiguous */
    } else if ((uint32_t)x->n_odt + count > XCP_MAX_ODTS) {
        xcp_send_err(x, XCP_ERR_MEMORY_OVERFLOW);
    } else {
        x->daq[list].first_odt = x->n_odt;
        x->daq[list].n_odts = count;
        x->n_odt = (uint16_t)(x->n_odt + count);
        x->daq_state = XCP_DAQ_ODTS_ALLOCATED;
        reply_ok(x);
    }
}

/* The ODT addressed by (list, odt) or NULL. */
static xcp_odt_t *find_odt(xcp_slave_t *x, uint16_t list, uint8_t odt)
{
    if (list >= x->n_daq || odt >= x->daq[list].n_odts) {
        return NULL;
    }
    return &x->odt[x->daq[list].first_odt + odt];
}

static void cmd_alloc_odt_entry(xcp_slave_t *x, const uint8_t *p)
{
    const uint16_t list = xcp_get_u16(&p[2]);
    xcp_odt_t *odt = find_odt(x, list, p[4]);
    const uint8_t count = p[5];
    if (x->daq_state != XCP_DAQ_ODTS_ALLOCATED && x->daq_state != XCP_DAQ_ENTRIES_ALLOCATED) {
        xcp_send_err(x, XCP_ERR_SEQUENCE);
    } else if (odt == NULL) {
        xcp_send_err(x, XCP_ERR_OUT_OF_RANGE);
    } else if (list_frozen(&x->daq[list])) {
        xcp_send_err(x, XCP_ERR_DAQ_ACTIVE);
    } else if (odt->n_entries != 0u) {
        xcp_send_err(x, XCP_ERR_SEQUENCE);
    } else if ((uint32_t)x->n_entry + count > XCP_MAX_ODT_ENTRIES) {
        xcp_send_err(x, XCP_ERR_MEMORY_OVERFLOW);
    } else {
        odt->first_entry = x->n_entry;
        odt->n_entries = count;
        memset(&x->entry[x->n_entry], 0, count * sizeof x->entry[0]);
        x->n_entry = (uint16_t)(x->n_entry + count);
        x->daq_state = XCP_DAQ_ENTRIES_ALLOCATED;
        reply_ok(x);
    }
}

/* ---- configuration ------------------------------------------------------------------ */

static void cmd_set_daq_ptr(xcp_slave_t *x, const uint8_t *p)
{
    const uint16_t list = xcp_get_u16(&p[2]);
    const xcp_odt_t *odt = find_odt(x, list, p[4]);
    if (odt == NULL || p[5] >= odt->n_entries) {
        xcp_send_err(x, XCP_ERR_OUT_OF_RANGE);
    } else if (x->daq[list].running) {
        xcp_send_err(x, XCP_ERR_DAQ_ACTIVE);
    } else {
        x->ptr_daq = list;
        x->ptr_odt = p[4];
        x->ptr_entry = p[5];
        x->ptr_valid = 1u;
        reply_ok(x);
    }
}

/* Why WRITE_DAQ `p` at the DAQ pointer must be refused, or 0: a frozen list, an entry past
 * the ODT's end, bit entries, sizes, extensions, or an ODT that would no longer fit in one
 * DTO (the entry rewritten counts with its new size only). */
static uint8_t check_write_daq(const xcp_slave_t *x, const uint8_t *p, const xcp_odt_t **odt)
{
    const xcp_daq_list_t *l;
    uint32_t others;
    if (!x->ptr_valid) {
        return XCP_ERR_SEQUENCE;
    }
    l = &x->daq[x->ptr_daq];
    if (list_frozen(l)) {
        return XCP_ERR_DAQ_ACTIVE;
    }
    *odt = &x->odt[l->first_odt + x->ptr_odt];
    if (x->ptr_entry >= (*odt)->n_entries || p[1] != ENTRY_NO_BIT || p[2] == 0u ||
        p[2] > XCP_MAX_ODT_ENTRY_SIZE || p[3] != 0u) {
        return XCP_ERR_OUT_OF_RANGE;
    }
    others = odt_wire_size(x, *odt, x->ptr_odt == 0u) -
             x->entry[(*odt)->first_entry + x->ptr_entry].size;
    return others + p[2] > XCP_MAX_DTO ? XCP_ERR_DAQ_CONFIG : 0u;
}

static void cmd_write_daq(xcp_slave_t *x, const uint8_t *p)
{
    const xcp_odt_t *odt = NULL;
    const uint8_t *src;
    const uint8_t err = check_write_daq(x, p, &odt);
    if (err != 0u) {
        xcp_send_err(x, err);
        return;
    }
    src = xcp_resolve_read(x, xcp_get_u32(&p[4]), p[2]);
    if (src == NULL) {
        xcp_send_err(x, XCP_ERR_ACCESS_DENIED);
        return;
    }
    x->entry[odt->first_entry + x->ptr_entry].src = src;
    x->entry[odt->first_entry + x->ptr_entry].size = p[2];
    x->ptr_entry++; /* WRITE_DAQ auto-increments the DAQ pointer */
    reply_ok(x);
}

static void cmd_set_daq_list_mode(xcp_slave_t *x, const uint8_t *p)
{
    const uint16_t list = xcp_get_u16(&p[2]);
    const uint16_t event = xcp_get_u16(&p[4]);
    const uint8_t unsupported = XCP_DAQ_MODE_DIRECTION_STIM | XCP_DAQ_MODE_PID_OFF;
    if (list >= x->n_daq || event >= x->n_events) {
        xcp_send_err(x, XCP_ERR_OUT_OF_RANGE);
    } else if ((p[1] & unsupported) != 0u) {
        xcp_send_err(x, XCP_ERR_MODE_NOT_VALID);
    } else if (x->daq[list].running) {
        xcp_send_err(x, XCP_ERR_DAQ_ACTIVE);
    } else {
        x->daq[list].mode = p[1];
        x->daq[list].event = event;
        x->daq[list].prescaler = p[6] == 0u ? 1u : p[6];
        x->daq[list].prescaler_count = 0u;
        x->daq[list].priority = p[7];
        reply_ok(x);
    }
}

static void cmd_start_stop_daq_list(xcp_slave_t *x, const uint8_t *p)
{
    const uint16_t list = xcp_get_u16(&p[2]);
    xcp_daq_list_t *l;
    if (list >= x->n_daq || p[1] > 2u) {
        xcp_send_err(x, XCP_ERR_OUT_OF_RANGE);
        return;
    }
    l = &x->daq[list];
    if (p[1] != 0u && !list_startable(x, l)) {
        xcp_send_err(x, XCP_ERR_DAQ_CONFIG);
        return;
    }
    if (p[1] == 0u) {
        l->running = 0u;
        l->selected = 0u; /* stopped: free to change again */
    } else if (p[1] == 1u) {
        l->running = 1u;
        l->prescaler_count = 0u;
    } else {
        l->selected = 1u;
    }
    x->res[1] = (uint8_t)l->first_odt; /* FIRST_PID */
    xcp_send_res(x, 2u);
}

/* Mode 0 stops every list, 1 starts the selected ones, 2 stops the selected ones; the
 * selection is cleared. A selected list that may not run refuses the whole command and
 * changes nothing (all of the selection starts, or none of it). */
static void cmd_start_stop_synch(xcp_slave_t *x, const uint8_t *p)
{
    if (p[1] > 2u) {
        xcp_send_err(x, XCP_ERR_OUT_OF_RANGE);
        return;
    }
    for (uint16_t i = 0u; p[1] == 1u && i < x->n_daq; ++i) {
        if (x->daq[i].selected && !list_startable(x, &x->daq[i])) {
            xcp_send_err(x, XCP_ERR_DAQ_CONFIG);
            return;
        }
    }
    for (uint16_t i = 0u; i < x->n_daq; ++i) {
        xcp_daq_list_t *l = &x->daq[i];
        if (p[1] == 0u) {
            l->running = 0u;
        } else if (l->selected) {
            l->running = p[1] == 1u ? 1u : 0u;
            l->prescaler_count = 0u;
        }
        l->selected = 0u;
    }
    reply_ok(x);
}

/* ---- information -------------------------------------------------------------------- */

static uint32_t clock_us(const xcp_slave_t *x)
{
    const uint64_t ns = x->cfg.clock_ns != NULL ? x->cfg.clock_ns(x->cfg.clock_ctx) : x->now_ns;
    return (uint32_t)(ns / 1000u);
}

static void cmd_get_daq_clock(xcp_slave_t *x)
{
    x->res[1] = 0u;
    x->res[2] = 0u; /* trigger info */
    x->res[3] = 0u; /* payload format: legacy 32-bit slave clock */
    xcp_put_u32(&x->res[4], clock_us(x));
    xcp_send_res(x, 8u);
}

static void cmd_get_daq_processor_info(xcp_slave_t *x)
{
    x->res[1] = DAQ_PROPERTIES;
    xcp_put_u16(&x->res[2], (uint16_t)XCP_MAX_DAQ_LISTS);
    xcp_put_u16(&x->res[4], x->n_events);
    x->res[6] = 0u; /* MIN_DAQ: no predefined lists */
    x->res[7] = DAQ_KEY_BYTE;
    xcp_send_res(x, 8u);
}

static void cmd_get_daq_resolution_info(xcp_slave_t *x)
{
    x->res[1] = 1u;
    x->res[2] = (uint8_t)XCP_MAX_ODT_ENTRY_SIZE;
    x->res[3] = 1u;
    x->res[4] = 0u; /* no STIM */
    x->res[5] = TIMESTAMP_MODE;
    xcp_put_u16(&x->res[6], TIMESTAMP_TICKS);
    xcp_send_res(x, 8u);
}

/* Cycle time as XCP (cycle, unit), unit n = 10^n ns: exact where it can be (1 ms is 1 x
 * unit 6, as the A2L EVENT says), rounded down only when it does not fit a byte. */
static void encode_cycle(uint32_t cycle_ns, uint8_t *cycle, uint8_t *unit)
{
    uint8_t u = 0u;
    while (u < 9u && cycle_ns > 0u && (cycle_ns > 255u || cycle_ns % 10u == 0u)) {
        cycle_ns /= 10u;
        u++;
    }
    *cycle = (uint8_t)(cycle_ns > 255u ? 255u : cycle_ns);
    *unit = u;
}

static void cmd_get_daq_event_info(xcp_slave_t *x, const uint8_t *p)
{
    const uint16_t ev = xcp_get_u16(&p[2]);
    if (ev >= x->n_events) {
        xcp_send_err(x, XCP_ERR_OUT_OF_RANGE);
        return;
    }
    x->res[1] = EVENT_PROPERTIES_DAQ;
    x->res[2] = (uint8_t)XCP_MAX_DAQ_LISTS;
    x->res[3] = 0u; /* no name upload: the A2L carries the name */
    encode_cycle(x->events[ev].cycle_ns, &x->res[4], &x->res[5]);
    x->res[6] = 0u;
    xcp_send_res(x, 7u);
}

/* ---- dispatch ----------------------------------------------------------------------- */

/* The DAQ commands open before the DAQ resource is unlocked: they only describe the slave. */
static int daq_info_command(uint8_t cmd)
{
    return cmd == XCP_CMD_GET_DAQ_CLOCK || cmd == XCP_CMD_GET_DAQ_PROCESSOR_INFO ||
           cmd == XCP_CMD_GET_DAQ_RESOLUTION_INFO || cmd == XCP_CMD_GET_DAQ_EVENT_INFO;
}

/* Without the key nothing can be allocated, written, selected or started: a blind or spoofed
 * master cannot turn the target into a DTO reflector (issue 10, item 16). */
void xcp_daq_handle(xcp_slave_t *x, const uint8_t *p, size_t size)
{
    (void)size; /* the caller checked the minimum length of each command */
    if ((x->protection & XCP_RES_DAQ) != 0u && !daq_info_command(p[0])) {
        xcp_send_err(x, XCP_ERR_ACCESS_LOCKED);
        return;
    }
    switch (p[0]) {
    case XCP_CMD_FREE_DAQ: xcp_daq_free(x); reply_ok(x); break;
    case XCP_CMD_ALLOC_DAQ: cmd_alloc_daq(x, p); break;
    case XCP_CMD_ALLOC_ODT: cmd_alloc_odt(x, p); break;
    case XCP_CMD_ALLOC_ODT_ENTRY: cmd_alloc_odt_entry(x, p); break;
    case XCP_CMD_SET_DAQ_PTR: cmd_set_daq_ptr(x, p); break;
    case XCP_CMD_WRITE_DAQ: cmd_write_daq(x, p); break;
    case XCP_CMD_SET_DAQ_LIST_MODE: cmd_set_daq_list_mode(x, p); break;
    case XCP_CMD_START_STOP_DAQ_LIST: cmd_start_stop_daq_list(x, p); break;
    case XCP_CMD_START_STOP_SYNCH: cmd_start_stop_synch(x, p); break;
    case XCP_CMD_GET_DAQ_CLOCK: cmd_get_daq_clock(x); break;
    case XCP_CMD_GET_DAQ_PROCESSOR_INFO: cmd_get_daq_processor_info(x); break;
    case XCP_CMD_GET_DAQ_RESOLUTION_INFO: cmd_get_daq_resolution_info(x); break;
    case XCP_CMD_GET_DAQ_EVENT_INFO: cmd_get_daq_event_info(x, p); break;
    default:
        x->stats.cmd_unknown++;
        xcp_send_err(x, XCP_ERR_CMD_UNKNOWN);
        break;
    }
}

/* ---- sampling ----------------------------------------------------------------------- */

/* One DTO: PID, timestamp (first ODT), entries. The copy is bounded by the buffer itself,
 * not by what the list says: an ODT that does not fit (the invariant broken) is dropped. */
static void send_odt(xcp_slave_t *x, const xcp_odt_t *odt, uint16_t pid, int first,
                     uint32_t ts_us)
{
    uint32_t n = 0u;
    x->dto[n++] = (uint8_t)pid;
    if (first) {
        xcp_put_u32(&x->dto[n], ts_us);
        n += TIMESTAMP_BYTES;
    }
    for (uint16_t e = 0u; e < odt->n_entries; ++e) {
        const xcp_odt_entry_t *en = &x->entry[odt->first_entry + e];
        if (en->size > sizeof x->dto - n) {
            x->stats.dto_dropped++;
            return;
        }
        if (en->size != 0u) { /* an entry never written is skipped */
            memcpy(&x->dto[n], en->src, en->size);
            n += en->size;
        }
    }
    if (x->cfg.send(x->cfg.send_ctx, x->dto, (uint16_t)n) == 0) {
        x->stats.dto_sent++;
    } else {
        x->stats.dto_dropped++;
    }
}

void xcp_event(xcp_slave_t *x, uint16_t channel, uint64_t timestamp_ns)
{
    const uint32_t ts_us = (uint32_t)(timestamp_ns / 1000u);
    if (!x->connected) {
        return;
    }
    for (uint16_t i = 0u; i < x->n_daq; ++i) {
        xcp_daq_list_t *l = &x->daq[i];
        if (!l->running || l->event != channel) {
            continue;
        }
        if (++l->prescaler_count < l->prescaler) {
            continue;
        }
        l->prescaler_count = 0u;
        for (uint16_t k = 0u; k < l->n_odts; ++k) {
            send_odt(x, &x->odt[l->first_odt + k], (uint16_t)(l->first_odt + k), k == 0u, ts_us);
        }
    }
}
