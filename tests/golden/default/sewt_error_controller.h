/* generated from template block.h.j2 by sewt 0.1.0 — do not edit */
/*
 * sewt_error_controller: Error controller (paper §5.1, Fig. 9): PID on the roll angle through one common integrator, (paper §5.1 Fig. 9).
 * Definition: fdd7c864064efbd2d82c2209f7f7163b66b0d47f37e7c3515d91bbe6fdad83bb. CasADi step function sewt_error_controller_f: 59 operations.
 *
 * against the response the inner loop is designed to give (implicit model following).
 *
 * The inner loop tracks its command r = M_x,cmd through the ideal reference W_ref (§5.2,
 * Fig. 10: second order, ω_id, ζ_id), so the aircraft answers Φ̈_ref with W_ref·Φ̈_ref, not
 * instantly. Compared with Φ_ref itself, that designed lag looks like an angle error of
 * τ·Δp (τ = 2ζ_id/ω_id ≈ 0.14 s) after every rate change, which the integrator then recovers
 * by rolling faster than p_ref (p 23 °/s against a 15 °/s stick, issue 11). The errors are
 * therefore taken against the ideal reference of the outer loop, Φ_id = W_ref·Φ_ref and its
 * rate p_id = dΦ_id/dt (= W_ref·Φ̇_ref), one second-order filter on the angle:
 *
 *     ṗ_id = ω_id² (Φ_ref − Φ_id) − 2ζ_id ω_id p_id,   Φ̇_id = p_id
 *
 *     e_Φ = Φ_id − Φ,   e_p = p_id − p
 *     z_k+1 = clamp(z_k + Ts (k_int e_Φ + k_angle e_p) + k_rate (e_p,k − e_p,k−1), ±z_max)
 *     ṗ_cmd = Φ̈_ref + z_k+1
 *
 * The feed-forward Φ̈_ref goes to the inner loop unfiltered (it is r). k_int e_Φ integrates to
 * the I term, k_angle e_p (= k_angle ė_Φ) to the P term on angle, and the increment of k_rate
 * e_p to the D term. Because every path runs through z, clamping z is a complete anti-windup.
 * With an inner loop that achieves W_ref the error obeys s³ + k_rate s² + k_angle s + k_int = 0;
 * the gains default to the ones the design file was tuned with, the outer loop closed
 * (metadata loop_tuning.error_controller), else all three poles at −1 rad/s. ω_id, ζ_id
 * default to the design file's weights (`ref_omega_rad_s`, `ref_zeta`), else 10 rad/s, 0.7;
 * W_ref is integrated with semi-implicit Euler like the other blocks. Filtering the angle
 * (not integrating p_id) keeps Φ_id anchored to Φ_ref: no second open-loop integrator whose
 * rounding could drift apart from the reference's (it did by 1.5 % of the flap range in a
 * single-precision build).
 *
 * Engagement: while ctrl_enable is 0 the integrator is held at the value that gives zero
 * correction (z = 0), the ideal reference sits on the reference (Φ_id = Φ_ref,
 * p_id = Φ̇_ref) and the stored rate error follows the present one, so the D increment of the
 * first engaged step is k_rate times one step's change, not a jump from a stale value. With
 * the reference tracking the aircraft (reference_model.py) both errors are zero at
 * engagement and ṗ_cmd starts at Φ̈_ref = 0: no integrator runs open loop while disengaged.
 */
#ifndef SEWT_ERROR_CONTROLLER_H
#define SEWT_ERROR_CONTROLLER_H

#include "sewt_types.h"
#include "sewt_error_controller_casadi.h"

#define SEWT_ERROR_CONTROLLER_N_IN 6
#define SEWT_ERROR_CONTROLLER_N_OUT 2
#define SEWT_ERROR_CONTROLLER_N_STATE 4
#define SEWT_ERROR_CONTROLLER_N_PARAM 6

/* Inputs. */
typedef struct {
    sewt_real_t phi_ref_rad; /* [rad] reference roll angle */
    sewt_real_t phi_dot_ref_rad_s; /* [rad/s] reference roll rate */
    sewt_real_t phi_ddot_ref_rad_s2; /* [rad/s^2] reference roll acceleration (feed-forward) */
    sewt_real_t phi_rad; /* [rad] roll angle (aircraft simulation) */
    sewt_real_t p_rad_s; /* [rad/s] roll rate (aircraft simulation) */
    sewt_real_t ctrl_enable; /* [1] controller engaged (0/1) */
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
    sewt_real_t phi_id_rad; /* [rad] ideal roll angle, W_ref applied to the reference */
    sewt_real_t p_id_rad_s; /* [rad/s] ideal roll rate, the rate of phi_id */
} sewt_error_controller_state_t;

/* Tunable parameters: default value and allowed range in each comment. */
typedef struct {
    sewt_real_t k_rate_1_s; /* [1/s] default 2.625, range [0.0, 1000.0] */
    sewt_real_t k_angle_1_s2; /* [1/s^2] default 2.296875, range [0.0, 10000.0] */
    sewt_real_t k_int_1_s3; /* [1/s^3] default 0.669921875, range [0.0, 100000.0] */
    sewt_real_t integrator_limit_rad_s2; /* [rad/s^2] default 2.0, range [0.0, 100.0] */
    sewt_real_t ideal_omega_rad_s; /* [rad/s] default 40.0, range [0.10000000000000001, 200.0] */
    sewt_real_t ideal_zeta; /* [1] default 0.69999999999999996, range [0.10000000000000001, 2.0] */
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
    casadi_real u_vec[6];
    casadi_real x_vec[4];
    casadi_real p_vec[6];
    casadi_real x_next_vec[4];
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
