/* generated from template host_cmd_bounds.c.j2 by sewt 0.1.0 — do not edit */
#include "sewt_host_cmd_bounds.h"

#include <stddef.h>

#include "host_link.h"

/* name, offset in host_cmd_t, lo, hi (17 significant digits: exact doubles), kind (a switch
 * accepts exactly lo or hi). */
const xcp_bound_t sewt_host_cmd_bounds[SEWT_N_HOST_CMD_BOUNDS] = {
    /* [1] arm requests: the host increments it */
    {"arm_count", (uint32_t)offsetof(host_cmd_t, arm_count), 0.0, 1000000000.0, XCP_BOUND_RANGE},
    /* [1] disarm requests: the host increments it */
    {"disarm_count", (uint32_t)offsetof(host_cmd_t, disarm_count), 0.0, 1000000000.0, XCP_BOUND_RANGE},
    /* [1] fault acknowledgements: the host increments it */
    {"ack_count", (uint32_t)offsetof(host_cmd_t, ack_count), 0.0, 1000000000.0, XCP_BOUND_RANGE},
    /* [1] controller switch, 0 or 1 */
    {"ctrl_enable", (uint32_t)offsetof(host_cmd_t, ctrl_enable), 0.0, 1.0, XCP_BOUND_SWITCH},
    /* [1] gust load alleviation switch, 0 or 1 */
    {"gla_enable", (uint32_t)offsetof(host_cmd_t, gla_enable), 0.0, 1.0, XCP_BOUND_SWITCH},
    /* [rad/s] pilot stick: roll-rate command */
    {"stick_roll_rate_rad_s", (uint32_t)offsetof(host_cmd_t, stick_roll_rate_rad_s), -0.26179938779914941, 0.26179938779914941, XCP_BOUND_RANGE},
    /* [1] model-state resets (DISARMED only): the host increments it */
    {"reset_count", (uint32_t)offsetof(host_cmd_t, reset_count), 0.0, 1000000000.0, XCP_BOUND_RANGE},
};

/* Every member of host_cmd_t has its bound: a member added in C only fails the build. */
typedef char sewt_host_cmd_bounds_cover_all[
    (SEWT_N_HOST_CMD_BOUNDS * sizeof(double) == sizeof(host_cmd_t)) ? 1 : -1];
