/* generated from template host_cmd_bounds.h.j2 by sewt 0.1.0 — do not edit */
/*
 * XCP bounds of the operator commands (host_cmd_t, target_c/host_link.h), from
 * codegen/host_commands.py (manifest e62148f2dc2cabb556fe6b75cc68a1849c615d2a0611bc062422bee7b29580cd): the same numbers as the
 * A2L's cmd_* limits. The slave refuses any DOWNLOAD outside [lo, hi] or NaN.
 */
#ifndef SEWT_HOST_CMD_BOUNDS_H
#define SEWT_HOST_CMD_BOUNDS_H

#include "xcp_slave.h"

#define SEWT_N_HOST_CMD_BOUNDS 6

extern const xcp_bound_t sewt_host_cmd_bounds[SEWT_N_HOST_CMD_BOUNDS];

#endif /* SEWT_HOST_CMD_BOUNDS_H */
