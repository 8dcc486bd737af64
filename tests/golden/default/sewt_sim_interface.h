/* generated from template block.h.j2 by sewt 0.1.0 — do not edit */
/*
 * sewt_sim_interface: Simulation interface (paper §4.3): balance roll moment, tunnel scale → aircraft scale. (paper §4.3).
 * Definition: fdd7c864064efbd2d82c2209f7f7163b66b0d47f37e7c3515d91bbe6fdad83bb. CasADi step function sewt_sim_interface_f: 6 operations.
 *
 *
 *     M_x,AC = n_wings · k_M · M_x,WT
 *
 * Only the right wing is in the tunnel; the left wing is assumed to contribute the same rolling
 * moment (anti-symmetric deflection), hence n_wings = 2. k_M is the moment scale (25^4 for a
 * Froude-scaled 1:25 model).
 */
#ifndef SEWT_SIM_INTERFACE_H
#define SEWT_SIM_INTERFACE_H

#include "sewt_types.h"
#include "sewt_sim_interface_casadi.h"

#define SEWT_SIM_INTERFACE_N_IN 1
#define SEWT_SIM_INTERFACE_N_OUT 1
#define SEWT_SIM_INTERFACE_N_STATE 0
#define SEWT_SIM_INTERFACE_N_PARAM 2

/* Inputs. */
typedef struct {
    sewt_real_t mx_wt_nm; /* [N*m] balance roll moment, tunnel scale */
} sewt_sim_interface_in_t;

/* Outputs. */
typedef struct {
    sewt_real_t mx_ac_nm; /* [N*m] wing roll moment, aircraft scale, both wings */
} sewt_sim_interface_out_t;

/* States, carried explicitly from one step to the next. */
typedef struct {
    sewt_real_t none; /* stateless block: C99 forbids empty structs */
} sewt_sim_interface_state_t;

/* Tunable parameters: default value and allowed range in each comment. */
typedef struct {
    sewt_real_t moment_scale_wt_to_ac; /* [1] default 390625.0, range [1.0000000000000001e-09, 1000000000000000.0] */
    sewt_real_t n_wings; /* [1] default 2.0, range [1.0, 2.0] */
} sewt_sim_interface_params_t;

/* One instance: state, parameters and the static work arrays of the CasADi function.
 * Nothing is allocated; the arrays are sized from CasADi's *_SZ_* macros. */
typedef struct {
    sewt_sim_interface_state_t x;
    sewt_sim_interface_params_t p;
    const casadi_real *arg[sewt_sim_interface_f_SZ_ARG];
    casadi_real *res[sewt_sim_interface_f_SZ_RES];
    casadi_int iw[sewt_sim_interface_f_SZ_IW > 0 ? sewt_sim_interface_f_SZ_IW : 1];
    casadi_real w[sewt_sim_interface_f_SZ_W > 0 ? sewt_sim_interface_f_SZ_W : 1];
    casadi_real u_vec[1];
    casadi_real x_vec[1];
    casadi_real p_vec[2];
    casadi_real x_next_vec[1];
    casadi_real y_vec[1];
} sewt_sim_interface_t;

extern const sewt_sim_interface_state_t sewt_sim_interface_initial_state;
extern const sewt_sim_interface_params_t sewt_sim_interface_default_params;

/* State to its initial value, parameters to their defaults. Returns 0, or -1 if the
 * generated math was built for another real type than this file. */
int sewt_sim_interface_initialize(sewt_sim_interface_t *m);
/* One step of Ts = 0.001 s: outputs from (state, inputs, parameters), then the new state. */
void sewt_sim_interface_step(sewt_sim_interface_t *m, const sewt_sim_interface_in_t *in, sewt_sim_interface_out_t *out);
/* State back to its initial value; the instance may be initialized again. */
void sewt_sim_interface_terminate(sewt_sim_interface_t *m);

#endif /* SEWT_SIM_INTERFACE_H */
