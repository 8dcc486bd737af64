/* The host link: the XCP-on-Ethernet slave (target_c/xcp/) joined to the runtime.
 *
 * With --xcp the host measures everything through DAQ on one event channel (the 1 kHz step)
 * and writes parameters and operator commands as calibration segments, which only an
 * UNLOCKed session (seed & key, HMAC-SHA256 with the deploy key) may change. Writes land in
 * shadows and take effect together at the next step boundary.
 *
 * Operator commands are request COUNTERS, not level flags: the host increments
 * `arm_count` to ask for one arming. A level flag would re-trigger at every commit (any
 * parameter write) and could not express "arm again after a fault".
 *
 * Supervision: the target arms only while a supervising session exists, i.e. a keyed
 * master (UNLOCKed, session key) whose last authenticated heartbeat is at most
 * --link-timeout-ms old. Its loss in ARMED or ACTIVE (heartbeat stale, an authenticated
 * DISCONNECT, a pre-emption) is the HOST_LINK fault: neutral in the step it is seen,
 * latched; `ack` is refused until a supervising session exists again. DISARM is taken from
 * any source that reaches the port (logged with its address). */
#ifndef HOST_LINK_H
#define HOST_LINK_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

/* The operator's inputs: a calibration segment of doubles (the slave bounds float64s).
 * Their bounds are generated (sewt_host_cmd_bounds.c) from codegen/host_commands.py: a
 * member added here needs its entry there, or the build fails. */
typedef struct {
    double arm_count;             /* [1] incremented by the host: one arm request each */
    double disarm_count;          /* [1] one disarm request per increment */
    double ack_count;             /* [1] one fault acknowledgement per increment */
    double ctrl_enable;           /* [1] 0 or 1: controller switch */
    double gla_enable;            /* [1] 0 or 1: gust load alleviation switch */
    double stick_roll_rate_rad_s; /* [rad/s] pilot stick (roll-rate command) */
    double reset_count;           /* [1] one model-state reset per increment (DISARMED only) */
} host_cmd_t;

/* What the host monitors besides the model: one struct, one readable XCP region. */
typedef struct {
    uint32_t step_counter;  /* steps completed, incl. this one: gaps in DAQ = lost samples */
    uint32_t state;         /* sup_state_t */
    uint32_t faults;        /* latched fault bits */
    uint32_t last_faults;
    uint32_t tet_ns;        /* task execution time of the previous step */
    uint32_t tet_max_ns;
    uint64_t tet_sum_ns;    /* mean TET over an interval: d(sum) / d(step_counter) */
    uint32_t overruns;
    uint32_t skipped_periods;
    uint32_t consecutive_overruns;
    uint32_t daq_fresh;     /* 1: every DAQ message within its timeout */
    uint32_t daq_age_steps; /* the oldest DAQ message's age */
    uint32_t host_link_lost;
    uint32_t arm_rejects;
    uint32_t params_match;
    uint32_t commits;       /* calibration commits that took effect */
    uint32_t resets;        /* model-state resets done: a recording's replay restarts there */
    double flap1_rad;       /* flap angles after the limits (neutral unless ACTIVE) */
    double flap2_rad;
    double flap3_rad;
    double flap4_rad;
} target_telemetry_t;

struct sewt_target;

/* Open the XCP socket, read the key, register memory, start the sender thread.
 * 0, or -1 with a message. Only with opt.xcp_endpoint set. */
int host_link_initialize(struct sewt_target *t, char *err, size_t err_size);
/* Step start: serve the link (bounded), commit calibration, apply operator commands. */
void host_link_begin_step(struct sewt_target *t, uint64_t now_ns);
/* Step end: telemetry, then sample the DAQ lists of the step event. */
void host_link_end_step(struct sewt_target *t, uint64_t now_ns);
/* True while there is no supervising session (see above). */
bool host_link_lost(const struct sewt_target *t);
bool host_link_connected(const struct sewt_target *t);
uint16_t host_link_port(const struct sewt_target *t);
void host_link_terminate(struct sewt_target *t);

#endif /* HOST_LINK_H */
