/* XCP slave core (ASAM XCP 1.x): commands, memory access, seed & key, dynamic DAQ.
 *
 * Transport-independent: the transport hands in one XCP packet at a time
 * (xcp_handle_packet) and sends what the slave returns through config.send. The Ethernet
 * framing (LEN:u16 CTR:u16) lives in xcp_transport_udp.c.
 *
 * Threading contract: every function here is called from the one real-time thread, between
 * steps (xcp_udp_poll, xcp_commit_at_step_boundary, xcp_event). Nothing else touches the
 * slave, so no locks are needed and a DAQ sample always sees one consistent step.
 *
 * Memory: everything is in xcp_slave_t, which the runtime allocates statically; there is
 * no heap use at all. Limits are the XCP_MAX_* macros below.
 *
 * Safety:
 *  - every address from the network is checked against the table of regions the runtime
 *    registered (xcp_add_region / xcp_add_cal_segment); nothing else is ever read or written;
 *  - writes only go to calibration segments, only while the CAL/PAG resource is unlocked
 *    (seed & key), only whole parameters, and only values inside the parameter's [lo, hi]
 *    (NaN is rejected); they land in a shadow copy that xcp_commit_at_step_boundary() makes
 *    active in one go between two steps.
 *  - one resource bit protects every write: CAL/PAG. Parameters, arming requests and
 *    references are all calibration segments, so none of them can change before UNLOCK.
 *  - with cfg.auth_writes, an UNLOCK of CAL/PAG also derives a session key; from then on a
 *    write is accepted only as an authenticated USER_CMD (counter + truncated HMAC), plain
 *    DOWNLOADs are refused, and only an authenticated DISCONNECT ends the session. The
 *    supervising host proves it is alive with authenticated heartbeats (xcp_supervised).
 *  - DISARM (USER_CMD) is accepted from any source, keyed or not: the safe direction.
 *  - DAQ lists need the DAQ resource unlocked (seed & key) to be configured or started, so a
 *    master without the key cannot make the target stream; only the read-only DAQ info
 *    commands are open. A started list sends its ODTs once per event, nothing more. */
#ifndef XCP_SLAVE_H
#define XCP_SLAVE_H

#include <stddef.h>
#include <stdint.h>

#define XCP_MAX_CTO 252u            /* command/response packet size (bytes) */
#define XCP_MAX_DTO 1024u           /* DAQ packet size; one ODT fills at most one DTO */
#define XCP_MAX_REGIONS 16u         /* readable memory regions */
#define XCP_MAX_CAL_SEGMENTS 4u     /* writable (shadowed, bounded) segments */
#define XCP_MAX_EVENTS 4u           /* event channels */
#define XCP_MAX_DAQ_LISTS 8u
#define XCP_MAX_ODTS 64u            /* in total, all lists; PIDs 0..63 */
#define XCP_MAX_ODT_ENTRIES 512u    /* in total, all ODTs */
#define XCP_MAX_ODT_ENTRY_SIZE 248u /* bytes per ODT entry */
#define XCP_SEED_BYTES 32u
#define XCP_KEY_BYTES 32u           /* HMAC-SHA256 */
#define XCP_SECRET_MAX 64u
#define XCP_SECRET_MIN 16u          /* shorter secrets are refused at init */
#define XCP_TAG_BYTES 16u           /* truncated HMAC-SHA256 of authenticated commands */
#define XCP_CHALLENGE_BYTES 16u     /* pre-emption challenge (HELLO) */
#define XCP_UNLOCK_FREE_FAILURES 3u /* failed unlocks before the back-off starts */
#define XCP_UNLOCK_BACKOFF_MS 100u  /* first back-off; doubles per failure ... */
#define XCP_UNLOCK_BACKOFF_MAX_SHIFT 7u /* ... up to 100 ms << 7 = 12.8 s */

#define XCP_REGION_READ 0x01u

/* Send one XCP packet (no transport header). 0 on success, -1 if it could not be sent now
 * (the slave counts a dropped DTO and never retries inside a step). */
typedef int (*xcp_send_fn)(void *ctx, const uint8_t *packet, uint16_t size);
/* Fill `out` with `size` unpredictable bytes (seeds). 0 on success. */
typedef int (*xcp_random_fn)(void *ctx, uint8_t *out, size_t size);
/* Monotonic time in ns, the same clock the runtime passes to xcp_event (GET_DAQ_CLOCK). */
typedef uint64_t (*xcp_clock_fn)(void *ctx);

typedef struct {
    xcp_send_fn send;
    void *send_ctx;
    xcp_random_fn random;
    void *random_ctx;
    xcp_clock_fn clock_ns;
    void *clock_ctx;
    const uint8_t *secret; /* seed & key secret, copied at init; size 0 = never unlocks */
    size_t secret_size;
    uint32_t link_timeout_ms; /* supervision: heartbeat older than this → not supervised */
    uint8_t auth_writes; /* 1: after UNLOCK only authenticated writes (USER_CMD) count */
    /* GET_ID: the EPK (NUL-terminated, in static memory: registered readable at init, so
     * a master UPLOADs it from the A2L's ADDR_EPK) and the A2L's name without path and
     * extension. NULL: GET_ID answers length 0 for them. */
    const char *epk;
    const char *a2l_name;
} xcp_config_t;

#define XCP_BOUND_RANGE 0u  /* any value in [lo, hi] */
#define XCP_BOUND_SWITCH 1u /* exactly lo or hi (a boolean: 0 or 1) */

/* One writable float64 inside a calibration segment, with its allowed range. */
typedef struct {
    const char *name;
    uint32_t offset; /* bytes from the start of the segment */
    double lo;
    double hi;
    uint8_t kind; /* XCP_BOUND_RANGE (0, the default of older tables) or XCP_BOUND_SWITCH */
} xcp_bound_t;

/* Counters for diagnostics; all wrap at 2^32. Register &slave->stats as a read region to
 * measure them over XCP. */
typedef struct {
    uint32_t rx_packets;     /* well-framed packets handed to the command parser */
    uint32_t rx_malformed;   /* datagrams or frames rejected by the framing (short, bad LEN) */
    uint32_t rx_foreign;     /* datagrams from another peer while connected (DISARM, HELLO,
                                PREEMPT in them served) */
    uint32_t rx_unconnected; /* commands other than CONNECT while disconnected (ignored) */
    uint32_t cmd_errors;     /* ERR packets sent, all causes */
    uint32_t cmd_unknown;    /* ERR_CMD_UNKNOWN */
    uint32_t cmd_syntax;     /* ERR_CMD_SYNTAX: packet too short/long for its command */
    uint32_t unlock_failures;
    uint32_t writes_rejected; /* DOWNLOADs refused (locked, out of range, not writable) */
    uint32_t writes_accepted;
    uint32_t commits; /* shadow → active copies at a step boundary */
    uint32_t dto_sent;
    uint32_t dto_dropped; /* DTOs the transport could not send */
    uint32_t link_losses;      /* a supervised session's heartbeat went stale */
    uint32_t auth_accepted;    /* authenticated commands with a valid, fresh tag */
    uint32_t auth_rejected;    /* bad tag, stale counter, or no session key */
    uint32_t plain_writes_refused;     /* DOWNLOADs after the scheme is in force */
    uint32_t disconnects_refused;      /* unauthenticated DISCONNECT of a keyed session */
    uint32_t disarms;          /* DISARM requests, any source */
    uint32_t disarm_source_ip; /* network byte order, of the last DISARM (transport) */
    uint32_t disarm_source_port;
    uint32_t preemptions;      /* sessions ended by a keyed master's PREEMPT */
    uint32_t unlock_backoffs;  /* GET_SEED/PREEMPT refused during the back-off */
    uint32_t key_cmds_dropped; /* a second GET_SEED/UNLOCK/PREEMPT in one datagram */
    uint32_t sessions_terminated; /* EV_SESSION_TERMINATED sent */
    uint32_t rx_locked_cut; /* datagrams cut after their first message: nothing unlocked yet */
    uint32_t auth_cmds_dropped; /* an authenticated command past XCP_AUTH_PER_DATAGRAM */
} xcp_stats_t;

typedef struct {
    uint32_t addr; /* XCP address: the absolute address (non-PIE image, fits 32 bits) */
    uint32_t size;
    const uint8_t *base;
} xcp_region_t;

typedef struct {
    uint8_t *active;
    uint8_t *shadow;
    uint32_t addr; /* XCP address of the shadow: DOWNLOAD/UPLOAD go there */
    uint32_t size;
    const xcp_bound_t *bounds;
    uint16_t n_bounds;
    uint8_t dirty;
} xcp_cal_segment_t;

typedef struct {
    const uint8_t *src;
    uint8_t size;
} xcp_odt_entry_t;

typedef struct {
    uint16_t first_entry;
    uint16_t n_entries;
} xcp_odt_t;

typedef struct {
    uint16_t first_odt; /* also the PID of its first ODT (absolute ODT numbers) */
    uint16_t n_odts;
    uint16_t event;
    uint8_t mode;
    uint8_t prescaler;
    uint8_t prescaler_count;
    uint8_t priority;
    uint8_t selected;
    uint8_t running;
} xcp_daq_list_t;

typedef struct {
    const char *name;
    uint32_t cycle_ns;
} xcp_event_channel_t;

typedef enum {
    XCP_DAQ_FREED = 0,
    XCP_DAQ_LISTS_ALLOCATED,
    XCP_DAQ_ODTS_ALLOCATED,
    XCP_DAQ_ENTRIES_ALLOCATED
} xcp_daq_alloc_state_t;

typedef struct {
    xcp_config_t cfg;
    uint8_t secret[XCP_SECRET_MAX];
    size_t secret_size;

    uint8_t connected;
    uint8_t protection; /* resource bits still locked */
    uint8_t link_lost;  /* a supervised session went stale; cleared by a fresh heartbeat */
    uint8_t was_supervised;
    uint64_t last_rx_ns;
    uint64_t now_ns;    /* time of the packet being handled */

    uint8_t seed[XCP_SEED_BYTES];
    uint8_t seed_resource; /* 0 = no seed outstanding */
    uint8_t key[XCP_KEY_BYTES];
    uint8_t key_expected_total;
    uint8_t key_received;

    /* authenticated commands (cfg.auth_writes) */
    uint8_t keyed;        /* a session key exists: the scheme is in force */
    uint8_t session_key[32];
    uint32_t auth_counter; /* last accepted counter: the next must be larger */
    uint8_t tag_answers;   /* 1 while an authenticated command is answered (its RES/ERR) */
    uint64_t last_heartbeat_ns; /* 0 = none in this session */
    uint8_t challenge[XCP_CHALLENGE_BYTES];
    uint8_t preempted;     /* set by a successful PREEMPT; the transport takes it */
    uint32_t disarm_pending; /* DISARM requests not yet taken by the runtime */
    uint32_t unlock_fail_streak;
    uint64_t unlock_blocked_until_ns;

    uint32_t mta;

    xcp_region_t regions[XCP_MAX_REGIONS];
    uint16_t n_regions;
    xcp_cal_segment_t cal[XCP_MAX_CAL_SEGMENTS];
    uint16_t n_cal;
    xcp_event_channel_t events[XCP_MAX_EVENTS];
    uint16_t n_events;

    xcp_daq_alloc_state_t daq_state;
    xcp_daq_list_t daq[XCP_MAX_DAQ_LISTS];
    uint16_t n_daq;
    xcp_odt_t odt[XCP_MAX_ODTS];
    uint16_t n_odt;
    xcp_odt_entry_t entry[XCP_MAX_ODT_ENTRIES];
    uint16_t n_entry;
    uint16_t ptr_daq, ptr_odt, ptr_entry;
    uint8_t ptr_valid;

    uint8_t res[XCP_MAX_CTO];
    uint8_t dto[XCP_MAX_DTO];
    xcp_stats_t stats;
} xcp_slave_t;

/* Reset the slave and take the configuration. 0, or -1 if it is unusable (no send, secret
 * longer than XCP_SECRET_MAX or shorter than XCP_SECRET_MIN). */
int xcp_initialize(xcp_slave_t *x, const xcp_config_t *cfg);

/* Register a readable region (measurements). Returns 0, or -1 if the table is full or
 * `base` does not fit in 32 bits (a PIE build: addresses in the A2L would be wrong). */
int xcp_add_region(xcp_slave_t *x, const void *base, uint32_t size);

/* Register a calibration segment: `active` is what the model reads, `shadow` is where
 * DOWNLOAD writes (both `size` bytes, the A2L address is the shadow's). `bounds` lists every
 * writable float64 and must stay valid. The shadow is filled from `active` now. 0 or -1. */
int xcp_add_cal_segment(xcp_slave_t *x, void *active, void *shadow, uint32_t size,
                        const xcp_bound_t *bounds, uint16_t n_bounds);

/* Declare an event channel; returns its number, or -1 if the table is full. */
int xcp_add_event(xcp_slave_t *x, const char *name, uint32_t cycle_ns);

/* Handle one XCP packet (a command from the master). Never reads outside `packet[size]`. */
void xcp_handle_packet(xcp_slave_t *x, const uint8_t *packet, size_t size, uint64_t now_ns);

/* Step boundary: copy every changed shadow into its active segment. Call once per step,
 * before the model step. Returns the number of segments copied. */
int xcp_commit_at_step_boundary(xcp_slave_t *x);

/* Sample and send every running DAQ list bound to `channel`; call after the step. */
void xcp_event(xcp_slave_t *x, uint16_t channel, uint64_t timestamp_ns);

/* Link supervision: a supervised session whose heartbeat is older than link_timeout_ms
 * latches link_lost (counted) until the next fresh heartbeat. The session itself is kept:
 * a silent master keeps its session and DAQ. Called by the transport poll. */
void xcp_link_check(xcp_slave_t *x, uint64_t now_ns);

/* 1 after a supervised session's heartbeat went stale, until a fresh one. */
int xcp_link_lost(const xcp_slave_t *x);
/* 1 while a keyed session's last authenticated heartbeat is at most link_timeout_ms old:
 * the runtime arms only then, and its loss while armed is the HOST_LINK fault. */
int xcp_supervised(const xcp_slave_t *x, uint64_t now_ns);
/* DISARM requests received since the last call (any source); the runtime disarms on > 0. */
uint32_t xcp_take_disarm(xcp_slave_t *x);
/* Answer a packet from a source that is not the session's master: DISARM, HELLO and
 * PREEMPT are served (responses go through cfg.send, which the transport points at that
 * source); anything else is ignored. 1 if the packet was one of those three. */
int xcp_handle_foreign(xcp_slave_t *x, const uint8_t *packet, size_t size, uint64_t now_ns);
/* 1 once after a PREEMPT succeeded, and then the pre-empted session is ended here
 * (EV_SESSION_TERMINATED through cfg.send: call it with the old master as destination);
 * the transport then reserves the next CONNECT for the pre-empting source. */
int xcp_take_preempted(xcp_slave_t *x);
/* An authenticated USER_CMD (its tag costs an HMAC to check, ≈ 2.1 µs here): the transport
 * lets at most XCP_AUTH_PER_DATAGRAM through per datagram, so a forger packing a datagram
 * with bad tags in the master's name buys 2 checks, not 43 (8 datagrams a step: 16 checks
 * ≈ 35 µs instead of ≈ 730 µs, which overran). The keyed host sends one per datagram. */
#define XCP_AUTH_PER_DATAGRAM 2u
int xcp_is_auth_command(const uint8_t *packet, size_t size);

/* GET_SEED, UNLOCK or PREEMPT: the transport lets at most one through per datagram. */
int xcp_is_key_command(const uint8_t *packet, size_t size);
int xcp_is_connected(const xcp_slave_t *x);
/* Count a transport-level framing error (used by the transport). */
void xcp_count_malformed(xcp_slave_t *x);

/* End the session (EV_SESSION_TERMINATED first, stops DAQ) and forget the secret. */
void xcp_terminate(xcp_slave_t *x);

#endif /* XCP_SLAVE_H */
