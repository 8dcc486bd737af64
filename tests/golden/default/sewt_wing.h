/* generated from template block.h.j2 by sewt 0.1.0 — do not edit */
/*
 * sewt_wing: The stand-in wing as the tunnel presents it to the target, one 3 kHz DAQ sample per step. (paper Eq. 7, §6).
 * Definition: fdd7c864064efbd2d82c2209f7f7163b66b0d47f37e7c3515d91bbe6fdad83bb. CasADi step function sewt_wing_f: 1734 operations.
 *
 *
 *     PWM latch:  at each 560 Hz period edge the servo takes the newest pulse width
 *     angle       δ = (pulse − neutral) / (direction · gain)
 *     delay       the wing sees δ from `delay_samples` samples earlier (a FIFO in the state)
 *     wing        x⁺ = A_d x + B_d [δ_delayed; w_G],  y = C_d x⁺ + D_d [δ_delayed; w_G]
 *                 (Eq. 7, exact zero-order hold at 1/3000 s; the servo lag is in A, B)
 *     DAQ         counts = clamp(floor((y_meas + bias − offset) / scale + 0.5), raw_min, raw_max)
 *
 * This one definition is the wing of the SIL (host/sil/runner.py, through the generated
 * library or CasADi's own evaluation of it) and of the C virtual wind tunnel (target_c/vwt/),
 * so the live loop in lockstep is the SIL bit for bit. The time `t_s` of the sample is an
 * input: the caller forms it as k·Ts + (j·Ts)/3 (step k, sample j), the same double in Python
 * and C. The matrices are constants of the definition: a wing of its own is a block of its own.
 *
 * Wing: wing_default.toml (22 states, delay 6 samples, sha256 604d0805941f).
 */
#ifndef SEWT_WING_H
#define SEWT_WING_H

#include "sewt_types.h"
#include "sewt_wing_casadi.h"

#define SEWT_WING_N_IN 11
#define SEWT_WING_N_OUT 16
#define SEWT_WING_N_STATE 51
#define SEWT_WING_N_PARAM 0

/* Inputs. */
typedef struct {
    sewt_real_t flap1_pulse_ns; /* [ns] newest pulse width from the target, flap 1 */
    sewt_real_t flap2_pulse_ns; /* [ns] newest pulse width from the target, flap 2 */
    sewt_real_t flap3_pulse_ns; /* [ns] newest pulse width from the target, flap 3 */
    sewt_real_t flap4_pulse_ns; /* [ns] newest pulse width from the target, flap 4 */
    sewt_real_t gust_m_s; /* [m/s] vertical gust velocity, positive up */
    sewt_real_t t_s; /* [s] time of this sample: k*Ts + (j*Ts)/3 */
    sewt_real_t bias_mx_nm; /* [N*m] added to the measured balance moment (sensor offset) */
    sewt_real_t bias_acc1_m_s2; /* [m/s^2] added to accelerometer 1 */
    sewt_real_t bias_acc2_m_s2; /* [m/s^2] added to accelerometer 2 */
    sewt_real_t bias_acc3_m_s2; /* [m/s^2] added to accelerometer 3 */
    sewt_real_t bias_acc4_m_s2; /* [m/s^2] added to accelerometer 4 */
} sewt_wing_in_t;

/* Outputs. */
typedef struct {
    sewt_real_t balance_mx_raw; /* [counts] DAQ count of M_x,WT */
    sewt_real_t acc1_raw; /* [counts] DAQ count of accelerometer 1 */
    sewt_real_t acc2_raw; /* [counts] DAQ count of accelerometer 2 */
    sewt_real_t acc3_raw; /* [counts] DAQ count of accelerometer 3 */
    sewt_real_t acc4_raw; /* [counts] DAQ count of accelerometer 4 */
    sewt_real_t mx_wt_nm; /* [N*m] balance roll moment M_x,WT (before the DAQ) */
    sewt_real_t acc1_m_s2; /* [m/s^2] accelerometer 1, positive up */
    sewt_real_t acc2_m_s2; /* [m/s^2] accelerometer 2, positive up */
    sewt_real_t acc3_m_s2; /* [m/s^2] accelerometer 3, positive up */
    sewt_real_t acc4_m_s2; /* [m/s^2] accelerometer 4, positive up */
    sewt_real_t m_wr_x_nm; /* [N*m] wing-root bending moment */
    sewt_real_t m_wr_y_nm; /* [N*m] wing-root torsion moment */
    sewt_real_t flap1_applied_rad; /* [rad] flap 1 angle the servo was given this sample */
    sewt_real_t flap2_applied_rad; /* [rad] flap 2 angle the servo was given this sample */
    sewt_real_t flap3_applied_rad; /* [rad] flap 3 angle the servo was given this sample */
    sewt_real_t flap4_applied_rad; /* [rad] flap 4 angle the servo was given this sample */
} sewt_wing_out_t;

/* States, carried explicitly from one step to the next. */
typedef struct {
    sewt_real_t wing_x0; /* [1] q_bending1 */
    sewt_real_t wing_x1; /* [1] q_bending2 */
    sewt_real_t wing_x2; /* [1] q_torsion1 */
    sewt_real_t wing_x3; /* [1] qdot_bending1 */
    sewt_real_t wing_x4; /* [1] qdot_bending2 */
    sewt_real_t wing_x5; /* [1] qdot_torsion1 */
    sewt_real_t wing_x6; /* [1] wagner1_Q_bending1 */
    sewt_real_t wing_x7; /* [1] wagner1_Q_bending2 */
    sewt_real_t wing_x8; /* [1] wagner1_Q_torsion1 */
    sewt_real_t wing_x9; /* [1] wagner1_M_root_bending */
    sewt_real_t wing_x10; /* [1] wagner1_M_root_torsion */
    sewt_real_t wing_x11; /* [1] wagner2_Q_bending1 */
    sewt_real_t wing_x12; /* [1] wagner2_Q_bending2 */
    sewt_real_t wing_x13; /* [1] wagner2_Q_torsion1 */
    sewt_real_t wing_x14; /* [1] wagner2_M_root_bending */
    sewt_real_t wing_x15; /* [1] wagner2_M_root_torsion */
    sewt_real_t wing_x16; /* [1] kussner1 */
    sewt_real_t wing_x17; /* [1] kussner2 */
    sewt_real_t wing_x18; /* [1] flap1_rad */
    sewt_real_t wing_x19; /* [1] flap2_rad */
    sewt_real_t wing_x20; /* [1] flap3_rad */
    sewt_real_t wing_x21; /* [1] flap4_rad */
    sewt_real_t fifo0_flap1_rad; /* [rad] flap 1 angle, 6 samples old */
    sewt_real_t fifo0_flap2_rad; /* [rad] flap 2 angle, 6 samples old */
    sewt_real_t fifo0_flap3_rad; /* [rad] flap 3 angle, 6 samples old */
    sewt_real_t fifo0_flap4_rad; /* [rad] flap 4 angle, 6 samples old */
    sewt_real_t fifo1_flap1_rad; /* [rad] flap 1 angle, 5 samples old */
    sewt_real_t fifo1_flap2_rad; /* [rad] flap 2 angle, 5 samples old */
    sewt_real_t fifo1_flap3_rad; /* [rad] flap 3 angle, 5 samples old */
    sewt_real_t fifo1_flap4_rad; /* [rad] flap 4 angle, 5 samples old */
    sewt_real_t fifo2_flap1_rad; /* [rad] flap 1 angle, 4 samples old */
    sewt_real_t fifo2_flap2_rad; /* [rad] flap 2 angle, 4 samples old */
    sewt_real_t fifo2_flap3_rad; /* [rad] flap 3 angle, 4 samples old */
    sewt_real_t fifo2_flap4_rad; /* [rad] flap 4 angle, 4 samples old */
    sewt_real_t fifo3_flap1_rad; /* [rad] flap 1 angle, 3 samples old */
    sewt_real_t fifo3_flap2_rad; /* [rad] flap 2 angle, 3 samples old */
    sewt_real_t fifo3_flap3_rad; /* [rad] flap 3 angle, 3 samples old */
    sewt_real_t fifo3_flap4_rad; /* [rad] flap 4 angle, 3 samples old */
    sewt_real_t fifo4_flap1_rad; /* [rad] flap 1 angle, 2 samples old */
    sewt_real_t fifo4_flap2_rad; /* [rad] flap 2 angle, 2 samples old */
    sewt_real_t fifo4_flap3_rad; /* [rad] flap 3 angle, 2 samples old */
    sewt_real_t fifo4_flap4_rad; /* [rad] flap 4 angle, 2 samples old */
    sewt_real_t fifo5_flap1_rad; /* [rad] flap 1 angle, 1 samples old */
    sewt_real_t fifo5_flap2_rad; /* [rad] flap 2 angle, 1 samples old */
    sewt_real_t fifo5_flap3_rad; /* [rad] flap 3 angle, 1 samples old */
    sewt_real_t fifo5_flap4_rad; /* [rad] flap 4 angle, 1 samples old */
    sewt_real_t flap1_latched_ns; /* [ns] pulse width the servo holds, flap 1 */
    sewt_real_t flap2_latched_ns; /* [ns] pulse width the servo holds, flap 2 */
    sewt_real_t flap3_latched_ns; /* [ns] pulse width the servo holds, flap 3 */
    sewt_real_t flap4_latched_ns; /* [ns] pulse width the servo holds, flap 4 */
    sewt_real_t next_edge_s; /* [s] time of the next PWM period edge */
} sewt_wing_state_t;

/* Tunable parameters: default value and allowed range in each comment. */
typedef struct {
    sewt_real_t none; /* no parameters: C99 forbids empty structs */
} sewt_wing_params_t;

/* One instance: state, parameters and the static work arrays of the CasADi function.
 * Nothing is allocated; the arrays are sized from CasADi's *_SZ_* macros. */
typedef struct {
    sewt_wing_state_t x;
    sewt_wing_params_t p;
    const casadi_real *arg[sewt_wing_f_SZ_ARG];
    casadi_real *res[sewt_wing_f_SZ_RES];
    casadi_int iw[sewt_wing_f_SZ_IW > 0 ? sewt_wing_f_SZ_IW : 1];
    casadi_real w[sewt_wing_f_SZ_W > 0 ? sewt_wing_f_SZ_W : 1];
    casadi_real u_vec[11];
    casadi_real x_vec[51];
    casadi_real p_vec[1];
    casadi_real x_next_vec[51];
    casadi_real y_vec[16];
} sewt_wing_t;

extern const sewt_wing_state_t sewt_wing_initial_state;
extern const sewt_wing_params_t sewt_wing_default_params;

/* State to its initial value, parameters to their defaults. Returns 0, or -1 if the
 * generated math was built for another real type than this file. */
int sewt_wing_initialize(sewt_wing_t *m);
/* One step of Ts = 0.001 s: outputs from (state, inputs, parameters), then the new state. */
void sewt_wing_step(sewt_wing_t *m, const sewt_wing_in_t *in, sewt_wing_out_t *out);
/* State back to its initial value; the instance may be initialized again. */
void sewt_wing_terminate(sewt_wing_t *m);

#endif /* SEWT_WING_H */
