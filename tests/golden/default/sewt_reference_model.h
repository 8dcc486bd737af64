/* generated from template block.h.j2 by sewt 0.1.0 — do not edit */
/*
 * sewt_reference_model: Reference model (paper §5.1): second order with rate feed-forward. (paper §5.1 Fig. 8).
 * Definition: e62148f2dc2cabb556fe6b75cc68a1849c615d2a0611bc062422bee7b29580cd. CasADi step function sewt_reference_model_f: 24 operations.
 *
 *
 *     Φ̈_ref = ω0² (Φ_cmd − Φ_ref) + 2ζω0 (Φ̇_cmd − Φ̇_ref)
 *
 * Feeding the commanded rate into the damping term is the rate feed-forward: a pure rate
 * command is tracked without the lag of a plain second-order filter on the angle.
 * Integrated with semi-implicit Euler (rate first, then angle with the new rate), which keeps
 * the discrete poles inside the unit circle for any ω0·Ts < 1.
 */
#ifndef SEWT_REFERENCE_MODEL_H
#define SEWT_REFERENCE_MODEL_H

#include "sewt_types.h"
#include "sewt_reference_model_casadi.h"

#define SEWT_REFERENCE_MODEL_N_IN 2
#define SEWT_REFERENCE_MODEL_N_OUT 3
#define SEWT_REFERENCE_MODEL_N_STATE 2
#define SEWT_REFERENCE_MODEL_N_PARAM 2

/* Inputs. */
typedef struct {
    sewt_real_t phi_cmd_rad; /* [rad] commanded roll angle */
    sewt_real_t phi_dot_cmd_rad_s; /* [rad/s] commanded roll rate (feed-forward) */
} sewt_reference_model_in_t;

/* Outputs. */
typedef struct {
    sewt_real_t phi_ref_rad; /* [rad] reference roll angle */
    sewt_real_t phi_dot_ref_rad_s; /* [rad/s] reference roll rate */
    sewt_real_t phi_ddot_ref_rad_s2; /* [rad/s^2] reference roll acceleration */
} sewt_reference_model_out_t;

/* States, carried explicitly from one step to the next. */
typedef struct {
    sewt_real_t phi_ref_rad; /* [rad] reference roll angle */
    sewt_real_t phi_dot_ref_rad_s; /* [rad/s] reference roll rate */
} sewt_reference_model_state_t;

/* Tunable parameters: default value and allowed range in each comment. */
typedef struct {
    sewt_real_t omega0_rad_s; /* [rad/s] default 2.0, range [0.001, 50.0] */
    sewt_real_t zeta; /* [1] default 0.80000000000000004, range [0.001, 2.0] */
} sewt_reference_model_params_t;

/* One instance: state, parameters and the static work arrays of the CasADi function.
 * Nothing is allocated; the arrays are sized from CasADi's *_SZ_* macros. */
typedef struct {
    sewt_reference_model_state_t x;
    sewt_reference_model_params_t p;
    const casadi_real *arg[sewt_reference_model_f_SZ_ARG];
    casadi_real *res[sewt_reference_model_f_SZ_RES];
    casadi_int iw[sewt_reference_model_f_SZ_IW > 0 ? sewt_reference_model_f_SZ_IW : 1];
    casadi_real w[sewt_reference_model_f_SZ_W > 0 ? sewt_reference_model_f_SZ_W : 1];
    casadi_real u_vec[2];
    casadi_real x_vec[2];
    casadi_real p_vec[2];
    casadi_real x_next_vec[2];
    casadi_real y_vec[3];
} sewt_reference_model_t;

extern const sewt_reference_model_state_t sewt_reference_model_initial_state;
extern const sewt_reference_model_params_t sewt_reference_model_default_params;

/* State to its initial value, parameters to their defaults. Returns 0, or -1 if the
 * generated math was built for another real type than this file. */
int sewt_reference_model_initialize(sewt_reference_model_t *m);
/* One step of Ts = 0.001 s: outputs from (state, inputs, parameters), then the new state. */
void sewt_reference_model_step(sewt_reference_model_t *m, const sewt_reference_model_in_t *in, sewt_reference_model_out_t *out);
/* State back to its initial value; the instance may be initialized again. */
void sewt_reference_model_terminate(sewt_reference_model_t *m);

#endif /* SEWT_REFERENCE_MODEL_H */
