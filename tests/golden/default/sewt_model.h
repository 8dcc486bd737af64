/* generated from template block.h.j2 by sewt 0.1.0 — do not edit */
/*
 * sewt_model: The chained 1 kHz step: every block wired as on the target (paper Fig. 6 / Fig. 7). (paper Figs. 6-7).
 * Definition: fdd7c864064efbd2d82c2209f7f7163b66b0d47f37e7c3515d91bbe6fdad83bb. CasADi step function sewt_model_f: 683 operations.
 *
 *
 *     raw DAQ ─► daq_map ─► M_x,WT, acc ─┬────────────────────────────► inner_loop ─► flaps
 *                                         └─► sim_interface ─► roll_sim ─┐     ▲
 *     stick ─► pilot_command ─► reference_model ─► error_controller ◄──Φ,p┘     │
 *                                                    └─► control_interface ─M_x,cmd
 *
 * The roll simulation's outputs are its state at the start of the step, so the whole step
 * is one explicit pass. The PWM map stays a block of its own: the target applies its last
 * safety limits between the model and the pulse widths.
 */
#ifndef SEWT_MODEL_H
#define SEWT_MODEL_H

#include "sewt_types.h"
#include "sewt_model_casadi.h"

#define SEWT_MODEL_N_IN 8
#define SEWT_MODEL_N_OUT 22
#define SEWT_MODEL_N_STATE 29
#define SEWT_MODEL_N_PARAM 38

/* Inputs. */
typedef struct {
    sewt_real_t stick_roll_rate_rad_s; /* [rad/s] pilot stick roll-rate command */
    sewt_real_t ctrl_enable; /* [1] controller enable (0/1) */
    sewt_real_t gla_enable; /* [1] GLA feedback path enable (0/1) */
    sewt_real_t balance_mx_raw; /* [counts] balance roll moment, raw */
    sewt_real_t acc1_raw; /* [counts] wing-tip acceleration 1 (leading edge, inboard), raw */
    sewt_real_t acc2_raw; /* [counts] wing-tip acceleration 2 (trailing edge, inboard), raw */
    sewt_real_t acc3_raw; /* [counts] wing-tip acceleration 3 (leading edge, tip), raw */
    sewt_real_t acc4_raw; /* [counts] wing-tip acceleration 4 (trailing edge, tip), raw */
} sewt_model_in_t;

/* Outputs. */
typedef struct {
    sewt_real_t flap1_cmd_rad; /* [rad] flap 1 command, limited */
    sewt_real_t flap2_cmd_rad; /* [rad] flap 2 command, limited */
    sewt_real_t flap3_cmd_rad; /* [rad] flap 3 command, limited */
    sewt_real_t flap4_cmd_rad; /* [rad] flap 4 command, limited */
    sewt_real_t phi_cmd_rad; /* [rad] pilot-commanded roll angle */
    sewt_real_t phi_dot_cmd_rad_s; /* [rad/s] pilot-commanded roll rate */
    sewt_real_t attitude_weight; /* [1] 0 = RCAH, 1 = attitude control */
    sewt_real_t phi_ref_rad; /* [rad] reference roll angle */
    sewt_real_t phi_dot_ref_rad_s; /* [rad/s] reference roll rate */
    sewt_real_t phi_ddot_ref_rad_s2; /* [rad/s^2] reference roll acceleration */
    sewt_real_t pdot_cmd_ac_rad_s2; /* [rad/s^2] commanded roll acceleration, aircraft scale */
    sewt_real_t mx_cmd_wt_nm; /* [N*m] commanded roll moment, tunnel scale */
    sewt_real_t mx_wt_nm; /* [N*m] balance roll moment */
    sewt_real_t mx_ac_nm; /* [N*m] wing roll moment, aircraft scale, both wings */
    sewt_real_t acc1_m_s2; /* [m/s^2] wing-tip acceleration 1 (leading edge, inboard) */
    sewt_real_t acc2_m_s2; /* [m/s^2] wing-tip acceleration 2 (trailing edge, inboard) */
    sewt_real_t acc3_m_s2; /* [m/s^2] wing-tip acceleration 3 (leading edge, tip) */
    sewt_real_t acc4_m_s2; /* [m/s^2] wing-tip acceleration 4 (trailing edge, tip) */
    sewt_real_t phi_rad; /* [rad] roll angle */
    sewt_real_t p_rad_s; /* [rad/s] roll rate */
    sewt_real_t pdot_rad_s2; /* [rad/s^2] roll acceleration */
    sewt_real_t correction_rad_s2; /* [rad/s^2] error-controller correction (integrator output) */
} sewt_model_out_t;

/* States, carried explicitly from one step to the next. */
typedef struct {
    sewt_real_t roll_sim_phi_rad; /* [rad] roll angle */
    sewt_real_t roll_sim_p_rad_s; /* [rad/s] roll rate */
    sewt_real_t pilot_command_phi_cmd_int_rad; /* [rad] integrated commanded roll angle */
    sewt_real_t pilot_command_stick_fade; /* [1] stick authority fade-in since engagement, 0..1 */
    sewt_real_t reference_model_phi_ref_rad; /* [rad] reference roll angle */
    sewt_real_t reference_model_phi_dot_ref_rad_s; /* [rad/s] reference roll rate */
    sewt_real_t error_controller_integrator_rad_s2; /* [rad/s^2] common integrator */
    sewt_real_t error_controller_rate_error_prev_rad_s; /* [rad/s] rate error of the previous step */
    sewt_real_t error_controller_phi_id_rad; /* [rad] ideal roll angle, W_ref applied to the reference */
    sewt_real_t error_controller_p_id_rad_s; /* [rad/s] ideal roll rate, the rate of phi_id */
    sewt_real_t inner_loop_k0; /* [1] controller state */
    sewt_real_t inner_loop_k1; /* [1] controller state */
    sewt_real_t inner_loop_k2; /* [1] controller state */
    sewt_real_t inner_loop_k3; /* [1] controller state */
    sewt_real_t inner_loop_k4; /* [1] controller state */
    sewt_real_t inner_loop_k5; /* [1] controller state */
    sewt_real_t inner_loop_k6; /* [1] controller state */
    sewt_real_t inner_loop_k7; /* [1] controller state */
    sewt_real_t inner_loop_k8; /* [1] controller state */
    sewt_real_t inner_loop_k9; /* [1] controller state */
    sewt_real_t inner_loop_k10; /* [1] controller state */
    sewt_real_t inner_loop_k11; /* [1] controller state */
    sewt_real_t inner_loop_k12; /* [1] controller state */
    sewt_real_t inner_loop_flap1_prev_rad; /* [rad] previous flap command */
    sewt_real_t inner_loop_flap2_prev_rad; /* [rad] previous flap command */
    sewt_real_t inner_loop_flap3_prev_rad; /* [rad] previous flap command */
    sewt_real_t inner_loop_flap4_prev_rad; /* [rad] previous flap command */
    sewt_real_t inner_loop_ctrl_fade; /* [1] controller input fade-in since engagement, 0..1 */
    sewt_real_t inner_loop_gla_fade; /* [1] GLA feedback fade, 0..1 */
} sewt_model_state_t;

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
    sewt_real_t moment_scale_wt_to_ac; /* [1] default 390625.0, range [1.0000000000000001e-09, 1000000000000000.0] */
    sewt_real_t n_wings; /* [1] default 2.0, range [1.0, 2.0] */
    sewt_real_t jxx_kgm2; /* [kg*m^2] default 12000000.0, range [1.0000000000000001e-09, 1000000000000.0] */
    sewt_real_t jzz_kgm2; /* [kg*m^2] default 20000000.0, range [1.0000000000000001e-09, 1000000000000.0] */
    sewt_real_t jzx_kgm2; /* [kg*m^2] default 0.0, range [-1000000000000.0, 1000000000000.0] */
    sewt_real_t roll_damping_nms_rad; /* [N*m*s/rad] default -1500000.0, range [-1000000000000.0, 0.0] */
    sewt_real_t m_other_nm; /* [N*m] default 0.0, range [-1000000000000.0, 1000000000000.0] */
    sewt_real_t rcah_limit_rad; /* [rad] default 0.6108652381980153, range [0.0, 1.5] */
    sewt_real_t bank_limit_rad; /* [rad] default 1.0471975511965976, range [0.0, 1.5] */
    sewt_real_t stick_rate_limit_rad_s; /* [rad/s] default 0.26179938779914941, range [0.001, 1.6000000000000001] */
    sewt_real_t blend_band_rad; /* [rad] default 0.034906585039886591, range [0.0001, 0.20000000000000001] */
    sewt_real_t stick_fade_s; /* [s] default 3.0, range [0.001, 10.0] */
    sewt_real_t omega0_rad_s; /* [rad/s] default 2.0, range [0.001, 50.0] */
    sewt_real_t zeta; /* [1] default 0.80000000000000004, range [0.001, 2.0] */
    sewt_real_t ref_accel_limit_rad_s2; /* [rad/s^2] default 0.52359877559829882, range [0.001, 20.0] */
    sewt_real_t k_rate_1_s; /* [1/s] default 2.625, range [0.0, 1000.0] */
    sewt_real_t k_angle_1_s2; /* [1/s^2] default 2.296875, range [0.0, 10000.0] */
    sewt_real_t k_int_1_s3; /* [1/s^3] default 0.669921875, range [0.0, 100000.0] */
    sewt_real_t integrator_limit_rad_s2; /* [rad/s^2] default 2.0, range [0.0, 100.0] */
    sewt_real_t ideal_omega_rad_s; /* [rad/s] default 40.0, range [0.10000000000000001, 200.0] */
    sewt_real_t ideal_zeta; /* [1] default 0.69999999999999996, range [0.10000000000000001, 2.0] */
    sewt_real_t jxx_wt_kgm2; /* [kg*m^2] default 1.2287999999999999, range [1.0000000000000001e-09, 1000000000000.0] */
    sewt_real_t k_wt_ac; /* [1] default 25.0, range [1.0000000000000001e-09, 1000000000.0] */
    sewt_real_t flap_limit_rad; /* [rad] default 0.26179938779914941, range [0.0, 0.52359877559829882] */
    sewt_real_t flap_rate_limit_rad_s; /* [rad/s] default 8.7266462599716483, range [0.0, 87.266462599716476] */
    sewt_real_t engage_fade_s; /* [s] default 1.0, range [0.001, 10.0] */
    sewt_real_t gla_fade_s; /* [s] default 4.0, range [0.001, 10.0] */
    sewt_real_t gla_fade_out_s; /* [s] default 1.0, range [0.001, 10.0] */
} sewt_model_params_t;

/* One instance: state, parameters and the static work arrays of the CasADi function.
 * Nothing is allocated; the arrays are sized from CasADi's *_SZ_* macros. */
typedef struct {
    sewt_model_state_t x;
    sewt_model_params_t p;
    const casadi_real *arg[sewt_model_f_SZ_ARG];
    casadi_real *res[sewt_model_f_SZ_RES];
    casadi_int iw[sewt_model_f_SZ_IW > 0 ? sewt_model_f_SZ_IW : 1];
    casadi_real w[sewt_model_f_SZ_W > 0 ? sewt_model_f_SZ_W : 1];
    casadi_real u_vec[8];
    casadi_real x_vec[29];
    casadi_real p_vec[38];
    casadi_real x_next_vec[29];
    casadi_real y_vec[22];
} sewt_model_t;

extern const sewt_model_state_t sewt_model_initial_state;
extern const sewt_model_params_t sewt_model_default_params;

/* State to its initial value, parameters to their defaults. Returns 0, or -1 if the
 * generated math was built for another real type than this file. */
int sewt_model_initialize(sewt_model_t *m);
/* One step of Ts = 0.001 s: outputs from (state, inputs, parameters), then the new state. */
void sewt_model_step(sewt_model_t *m, const sewt_model_in_t *in, sewt_model_out_t *out);
/* State back to its initial value; the instance may be initialized again. */
void sewt_model_terminate(sewt_model_t *m);

#endif /* SEWT_MODEL_H */
