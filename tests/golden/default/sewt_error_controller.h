/* generated from template block.h.j2 by sewt 0.1.0 — do not edit */
/*
 * sewt_error_controller: Error controller (paper §5.1, Fig. 9): PID on the roll angle through one common integrator. (paper §5.1 Fig. 9).
 * Definition: e62148f2dc2cabb556fe6b75cc68a1849c615d2a0611bc062422bee7b29580cd. CasADi step function sewt_error_controller_f: 30 operations.
 *
 *
 * With e_Φ = Φ_ref − Φ and e_p = Φ̇_ref − p, the integrator z takes all three paths:
 *
 *     z_k+1 = clamp(z_k + Ts (k_int e_Φ + k_angle e_p) + k_rate (e_p,k − e_p,k−1), ±z_max)
 *     ṗ_cmd = Φ̈_ref + z_k+1
 *
 * k_int e_Φ integrates to the I term, k_angle e_p (= k_angle ė_Φ) to the P term on angle, and the
 * increment of k_rate e_p to the D term. Because every path runs through z, clamping z is a
 * complete anti-windup. With a perfect inner loop the error obeys s³ + k_rate s² + k_angle s +
 * k_int = 0; the defaults put all three poles at −1 rad/s, slow enough beside the robust
 * inner loop (W_ref at 10 rad/s) to keep ≈ 46° of outer-loop phase margin.
 */
#ifndef SEWT_ERROR_CONTROLLER_H
#define SEWT_ERROR_CONTROLLER_H

#include "sewt_types.h"
#include "sewt_error_controller_casadi.h"

#define SEWT_ERROR_CONTROLLER_N_IN 5
#define SEWT_ERROR_CONTROLLER_N_OUT 2
#define SEWT_ERROR_CONTROLLER_N_STATE 2
#define SEWT_ERROR_CONTROLLER_N_PARAM 4

/* Inputs. */
typedef struct {
    sewt_real_t phi_ref_rad; /* [rad] reference roll angle */
    sewt_real_t phi_dot_ref_rad_s; /* [rad/s] reference roll rate */
    sewt_real_t phi_ddot_ref_rad_s2; /* [rad/s^2] reference roll acceleration (feed-forward) */
    sewt_real_t phi_rad; /* [rad] roll angle (aircraft simulation) */
    sewt_real_t p_rad_s; /* [rad/s] roll rate (aircraft simulation) */
} sewt_error_controller_in_t;

/* Outputs. */
typedef struct {
    sewt_real_t pdot_cmd_ac_rad_s2; /* [rad/s^2] commanded roll acceleration, aircraft scale */
    sewt_real_t correction_rad_s2; /* [rad/s^2] error-controller correction (integrator output) */
} sewt_error_controller_out_t;

/* States, carried explicitly from one step to the next. */
typedef struct {
    sewt_real_t integrator_rad_s2; /* [rad/s^2] common integrator */
    sewt_real_t rate_error_prev_rad_s; /* [rad/s] rate error of the previous step */
} sewt_error_controller_state_t;

/* Tunable parameters: default value and allowed range in each comment. */
typedef struct {
    sewt_real_t k_rate_1_s; /* [1/s] default 3.0, range [0.0, 1000.0] */
    sewt_real_t k_angle_1_s2; /* [1/s^2] default 3.0, range [0.0, 10000.0] */
    sewt_real_t k_int_1_s3; /* [1/s^3] default 1.0, range [0.0, 100000.0] */
    sewt_real_t integrator_limit_rad_s2; /* [rad/s^2] default 2.0, range [0.0, 100.0] */
} sewt_error_controller_params_t;

/* One instance: state, parameters and the static work arrays of the CasADi function.
 * Nothing is allocated; the arrays are sized from CasADi's *_SZ_* macros. */
typedef struct {
    sewt_error_controller_state_t x;
    sewt_error_controller_params_t p;
    const casadi_real *arg[sewt_error_controller_f_SZ_ARG];
    casadi_real *res[sewt_error_controller_f_SZ_RES];
    casadi_int iw[sewt_error_controller_f_SZ_IW > 0 ? sewt_error_controller_f_SZ_IW : 1];
    casadi_real w[sewt_error_controller_f_SZ_W > 0 ? sewt_error_controller_f_SZ_W : 1];
    casadi_real u_vec[5];
    casadi_real x_vec[2];
    casadi_real p_vec[4];
    casadi_real x_next_vec[2];
    casadi_real y_vec[2];
} sewt_error_controller_t;

extern const sewt_error_controller_state_t sewt_error_controller_initial_state;
extern const sewt_error_controller_params_t sewt_error_controller_default_params;

/* State to its initial value, parameters to their defaults. Returns 0, or -1 if the
 * generated math was built for another real type than this file. */
int sewt_error_controller_initialize(sewt_error_controller_t *m);
/* One step of Ts = 0.001 s: outputs from (state, inputs, parameters), then the new state. */
void sewt_error_controller_step(sewt_error_controller_t *m, const sewt_error_controller_in_t *in, sewt_error_controller_out_t *out);
/* State back to its initial value; the instance may be initialized again. */
void sewt_error_controller_terminate(sewt_error_controller_t *m);

#endif /* SEWT_ERROR_CONTROLLER_H */
