/* generated from template block.h.j2 by sewt 0.1.0 — do not edit */
/*
 * sewt_daq_map: DAQ map (paper §6): raw DAQ counts → SI, one scale and offset per channel. (paper §6).
 * Definition: fdd7c864064efbd2d82c2209f7f7163b66b0d47f37e7c3515d91bbe6fdad83bb. CasADi step function sewt_daq_map_f: 30 operations.
 *
 *
 *     value = raw · scale + offset
 *
 * written as one multiply and one add (no fused multiply-add: the build pins
 * -ffp-contract=off), which is also how cantools scales a DBC signal, so decoding on the
 * target can be compared with cantools bit for bit.
 */
#ifndef SEWT_DAQ_MAP_H
#define SEWT_DAQ_MAP_H

#include "sewt_types.h"
#include "sewt_daq_map_casadi.h"

#define SEWT_DAQ_MAP_N_IN 5
#define SEWT_DAQ_MAP_N_OUT 5
#define SEWT_DAQ_MAP_N_STATE 0
#define SEWT_DAQ_MAP_N_PARAM 10

/* Inputs. */
typedef struct {
    sewt_real_t balance_mx_raw; /* [counts] balance roll moment, raw */
    sewt_real_t acc1_raw; /* [counts] wing-tip acceleration 1 (leading edge, inboard), raw */
    sewt_real_t acc2_raw; /* [counts] wing-tip acceleration 2 (trailing edge, inboard), raw */
    sewt_real_t acc3_raw; /* [counts] wing-tip acceleration 3 (leading edge, tip), raw */
    sewt_real_t acc4_raw; /* [counts] wing-tip acceleration 4 (trailing edge, tip), raw */
} sewt_daq_map_in_t;

/* Outputs. */
typedef struct {
    sewt_real_t mx_wt_nm; /* [N*m] balance roll moment */
    sewt_real_t acc1_m_s2; /* [m/s^2] wing-tip acceleration 1 (leading edge, inboard) */
    sewt_real_t acc2_m_s2; /* [m/s^2] wing-tip acceleration 2 (trailing edge, inboard) */
    sewt_real_t acc3_m_s2; /* [m/s^2] wing-tip acceleration 3 (leading edge, tip) */
    sewt_real_t acc4_m_s2; /* [m/s^2] wing-tip acceleration 4 (trailing edge, tip) */
} sewt_daq_map_out_t;

/* States, carried explicitly from one step to the next. */
typedef struct {
    sewt_real_t none; /* stateless block: C99 forbids empty structs */
} sewt_daq_map_state_t;

/* Tunable parameters: default value and allowed range in each comment. */
typedef struct {
    sewt_real_t balance_mx_scale; /* [N*m/count] default 0.0050000000000000001, range [-1000000000.0, 1000000000.0] */
    sewt_real_t balance_mx_offset; /* [N*m] default 0.0, range [-1000000000.0, 1000000000.0] */
    sewt_real_t acc1_scale; /* [m/s^2/count] default 0.0050000000000000001, range [-1000000000.0, 1000000000.0] */
    sewt_real_t acc1_offset; /* [m/s^2] default 0.0, range [-1000000000.0, 1000000000.0] */
    sewt_real_t acc2_scale; /* [m/s^2/count] default 0.0050000000000000001, range [-1000000000.0, 1000000000.0] */
    sewt_real_t acc2_offset; /* [m/s^2] default 0.0, range [-1000000000.0, 1000000000.0] */
    sewt_real_t acc3_scale; /* [m/s^2/count] default 0.0050000000000000001, range [-1000000000.0, 1000000000.0] */
    sewt_real_t acc3_offset; /* [m/s^2] default 0.0, range [-1000000000.0, 1000000000.0] */
    sewt_real_t acc4_scale; /* [m/s^2/count] default 0.0050000000000000001, range [-1000000000.0, 1000000000.0] */
    sewt_real_t acc4_offset; /* [m/s^2] default 0.0, range [-1000000000.0, 1000000000.0] */
} sewt_daq_map_params_t;

/* One instance: state, parameters and the static work arrays of the CasADi function.
 * Nothing is allocated; the arrays are sized from CasADi's *_SZ_* macros. */
typedef struct {
    sewt_daq_map_state_t x;
    sewt_daq_map_params_t p;
    const casadi_real *arg[sewt_daq_map_f_SZ_ARG];
    casadi_real *res[sewt_daq_map_f_SZ_RES];
    casadi_int iw[sewt_daq_map_f_SZ_IW > 0 ? sewt_daq_map_f_SZ_IW : 1];
    casadi_real w[sewt_daq_map_f_SZ_W > 0 ? sewt_daq_map_f_SZ_W : 1];
    casadi_real u_vec[5];
    casadi_real x_vec[1];
    casadi_real p_vec[10];
    casadi_real x_next_vec[1];
    casadi_real y_vec[5];
} sewt_daq_map_t;

extern const sewt_daq_map_state_t sewt_daq_map_initial_state;
extern const sewt_daq_map_params_t sewt_daq_map_default_params;

/* State to its initial value, parameters to their defaults. Returns 0, or -1 if the
 * generated math was built for another real type than this file. */
int sewt_daq_map_initialize(sewt_daq_map_t *m);
/* One step of Ts = 0.001 s: outputs from (state, inputs, parameters), then the new state. */
void sewt_daq_map_step(sewt_daq_map_t *m, const sewt_daq_map_in_t *in, sewt_daq_map_out_t *out);
/* State back to its initial value; the instance may be initialized again. */
void sewt_daq_map_terminate(sewt_daq_map_t *m);

#endif /* SEWT_DAQ_MAP_H */
