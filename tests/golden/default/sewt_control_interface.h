/* generated from template block.h.j2 by sewt 0.1.0 — do not edit */
/*
 * sewt_control_interface: Control interface (paper Eq. 8): commanded roll acceleration → commanded tunnel roll moment. (paper Eq. 8).
 * Definition: fdd7c864064efbd2d82c2209f7f7163b66b0d47f37e7c3515d91bbe6fdad83bb. CasADi step function sewt_control_interface_f: 8 operations.
 *
 *
 *     M_x,cmd,WT = ½ · J_xx,WT · k_WT-AC · ṗ_cmd,AC
 *
 * The ½ accounts for the single wing in the tunnel; k_WT-AC scales the acceleration between
 * the domains. The clamped wing cannot roll, so the roll acceleration is emulated by the moment.
 */
#ifndef SEWT_CONTROL_INTERFACE_H
#define SEWT_CONTROL_INTERFACE_H

#include "sewt_types.h"
#include "sewt_control_interface_casadi.h"

#define SEWT_CONTROL_INTERFACE_N_IN 1
#define SEWT_CONTROL_INTERFACE_N_OUT 1
#define SEWT_CONTROL_INTERFACE_N_STATE 0
#define SEWT_CONTROL_INTERFACE_N_PARAM 2

/* Inputs. */
typedef struct {
    sewt_real_t pdot_cmd_ac_rad_s2; /* [rad/s^2] commanded roll acceleration, aircraft scale */
} sewt_control_interface_in_t;

/* Outputs. */
typedef struct {
    sewt_real_t mx_cmd_wt_nm; /* [N*m] commanded roll moment, tunnel scale */
} sewt_control_interface_out_t;

/* States, carried explicitly from one step to the next. */
typedef struct {
    sewt_real_t none; /* stateless block: C99 forbids empty structs */
} sewt_control_interface_state_t;

/* Tunable parameters: default value and allowed range in each comment. */
typedef struct {
    sewt_real_t jxx_wt_kgm2; /* [kg*m^2] default 1.2287999999999999, range [1.0000000000000001e-09, 1000000000000.0] */
    sewt_real_t k_wt_ac; /* [1] default 25.0, range [1.0000000000000001e-09, 1000000000.0] */
} sewt_control_interface_params_t;

/* One instance: state, parameters and the static work arrays of the CasADi function.
 * Nothing is allocated; the arrays are sized from CasADi's *_SZ_* macros. */
typedef struct {
    sewt_control_interface_state_t x;
    sewt_control_interface_params_t p;
    const casadi_real *arg[sewt_control_interface_f_SZ_ARG];
    casadi_real *res[sewt_control_interface_f_SZ_RES];
    casadi_int iw[sewt_control_interface_f_SZ_IW > 0 ? sewt_control_interface_f_SZ_IW : 1];
    casadi_real w[sewt_control_interface_f_SZ_W > 0 ? sewt_control_interface_f_SZ_W : 1];
    casadi_real u_vec[1];
    casadi_real x_vec[1];
    casadi_real p_vec[2];
    casadi_real x_next_vec[1];
    casadi_real y_vec[1];
} sewt_control_interface_t;

extern const sewt_control_interface_state_t sewt_control_interface_initial_state;
extern const sewt_control_interface_params_t sewt_control_interface_default_params;

/* State to its initial value, parameters to their defaults. Returns 0, or -1 if the
 * generated math was built for another real type than this file. */
int sewt_control_interface_initialize(sewt_control_interface_t *m);
/* One step of Ts = 0.001 s: outputs from (state, inputs, parameters), then the new state. */
void sewt_control_interface_step(sewt_control_interface_t *m, const sewt_control_interface_in_t *in, sewt_control_interface_out_t *out);
/* State back to its initial value; the instance may be initialized again. */
void sewt_control_interface_terminate(sewt_control_interface_t *m);

#endif /* SEWT_CONTROL_INTERFACE_H */
