/* generated from template xcp_bounds.h.j2 by sewt 0.1.0 — do not edit */
/*
 * XCP calibration bounds of the model parameters (sewt_model_params_t), from the
 * definitions (manifest fdd7c864064efbd2d82c2209f7f7163b66b0d47f37e7c3515d91bbe6fdad83bb).
 * The XCP slave refuses any DOWNLOAD whose value is outside [lo, hi] or NaN.
 */
#ifndef SEWT_XCP_BOUNDS_H
#define SEWT_XCP_BOUNDS_H

#include "sewt_model.h"
#include "xcp_slave.h"

#define SEWT_XCP_N_PARAM_BOUNDS 38

extern const xcp_bound_t sewt_xcp_param_bounds[SEWT_XCP_N_PARAM_BOUNDS];

/* Register the model with the slave: the whole sewt_model_t as readable (states, active
 * parameters), and its parameters as a calibration segment whose DOWNLOAD target is
 * `shadow` (the A2L CHARACTERISTIC addresses). Inputs, outputs and runtime variables are
 * the runtime's to register with xcp_add_region. 0, or -1 (tables full, PIE addresses). */
int sewt_xcp_attach_model(xcp_slave_t *x, sewt_model_t *model, sewt_model_params_t *shadow);

#endif /* SEWT_XCP_BOUNDS_H */
