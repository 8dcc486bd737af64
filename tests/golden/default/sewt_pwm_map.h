/* generated from template block.h.j2 by sewt 0.1.0 — do not edit */
/*
 * sewt_pwm_map: PWM map (paper §6): flap angle → servo pulse width in whole nanoseconds. (paper §6).
 * Definition: fdd7c864064efbd2d82c2209f7f7163b66b0d47f37e7c3515d91bbe6fdad83bb. CasADi step function sewt_pwm_map_f: 49 operations.
 *
 *
 *     pulse = clamp(round(neutral + direction · gain · δ), min, max)
 *
 * Rounded half up with floor(x + 0.5), so the value written to the PWM duty cycle is the
 * same integer on the target and in the Python model. The clamp keeps every pulse inside the
 * servo's range even if the angle were not already limited.
 */
#ifndef SEWT_PWM_MAP_H
#define SEWT_PWM_MAP_H

#include "sewt_types.h"
#include "sewt_pwm_map_casadi.h"

#define SEWT_PWM_MAP_N_IN 4
#define SEWT_PWM_MAP_N_OUT 4
#define SEWT_PWM_MAP_N_STATE 0
#define SEWT_PWM_MAP_N_PARAM 16

/* Inputs. */
typedef struct {
    sewt_real_t flap1_cmd_rad; /* [rad] flap 1 command */
    sewt_real_t flap2_cmd_rad; /* [rad] flap 2 command */
    sewt_real_t flap3_cmd_rad; /* [rad] flap 3 command */
    sewt_real_t flap4_cmd_rad; /* [rad] flap 4 command */
} sewt_pwm_map_in_t;

/* Outputs. */
typedef struct {
    sewt_real_t flap1_pulse_ns; /* [ns] flap 1 pulse width */
    sewt_real_t flap2_pulse_ns; /* [ns] flap 2 pulse width */
    sewt_real_t flap3_pulse_ns; /* [ns] flap 3 pulse width */
    sewt_real_t flap4_pulse_ns; /* [ns] flap 4 pulse width */
} sewt_pwm_map_out_t;

/* States, carried explicitly from one step to the next. */
typedef struct {
    sewt_real_t none; /* stateless block: C99 forbids empty structs */
} sewt_pwm_map_state_t;

/* Tunable parameters: default value and allowed range in each comment. */
typedef struct {
    sewt_real_t flap1_neutral_ns; /* [ns] default 760000.0, range [0.0, 1785714.2857142857] */
    sewt_real_t flap1_gain_ns_per_rad; /* [ns/rad] default 509295.79999999999, range [-100000000.0, 100000000.0] */
    sewt_real_t flap1_min_ns; /* [ns] default 400000.0, range [0.0, 1785714.2857142857] */
    sewt_real_t flap1_max_ns; /* [ns] default 1120000.0, range [0.0, 1785714.2857142857] */
    sewt_real_t flap2_neutral_ns; /* [ns] default 760000.0, range [0.0, 1785714.2857142857] */
    sewt_real_t flap2_gain_ns_per_rad; /* [ns/rad] default 509295.79999999999, range [-100000000.0, 100000000.0] */
    sewt_real_t flap2_min_ns; /* [ns] default 400000.0, range [0.0, 1785714.2857142857] */
    sewt_real_t flap2_max_ns; /* [ns] default 1120000.0, range [0.0, 1785714.2857142857] */
    sewt_real_t flap3_neutral_ns; /* [ns] default 760000.0, range [0.0, 1785714.2857142857] */
    sewt_real_t flap3_gain_ns_per_rad; /* [ns/rad] default 509295.79999999999, range [-100000000.0, 100000000.0] */
    sewt_real_t flap3_min_ns; /* [ns] default 400000.0, range [0.0, 1785714.2857142857] */
    sewt_real_t flap3_max_ns; /* [ns] default 1120000.0, range [0.0, 1785714.2857142857] */
    sewt_real_t flap4_neutral_ns; /* [ns] default 760000.0, range [0.0, 1785714.2857142857] */
    sewt_real_t flap4_gain_ns_per_rad; /* [ns/rad] default 509295.79999999999, range [-100000000.0, 100000000.0] */
    sewt_real_t flap4_min_ns; /* [ns] default 400000.0, range [0.0, 1785714.2857142857] */
    sewt_real_t flap4_max_ns; /* [ns] default 1120000.0, range [0.0, 1785714.2857142857] */
} sewt_pwm_map_params_t;

/* One instance: state, parameters and the static work arrays of the CasADi function.
 * Nothing is allocated; the arrays are sized from CasADi's *_SZ_* macros. */
typedef struct {
    sewt_pwm_map_state_t x;
    sewt_pwm_map_params_t p;
    const casadi_real *arg[sewt_pwm_map_f_SZ_ARG];
    casadi_real *res[sewt_pwm_map_f_SZ_RES];
    casadi_int iw[sewt_pwm_map_f_SZ_IW > 0 ? sewt_pwm_map_f_SZ_IW : 1];
    casadi_real w[sewt_pwm_map_f_SZ_W > 0 ? sewt_pwm_map_f_SZ_W : 1];
    casadi_real u_vec[4];
    casadi_real x_vec[1];
    casadi_real p_vec[16];
    casadi_real x_next_vec[1];
    casadi_real y_vec[4];
} sewt_pwm_map_t;

extern const sewt_pwm_map_state_t sewt_pwm_map_initial_state;
extern const sewt_pwm_map_params_t sewt_pwm_map_default_params;

/* State to its initial value, parameters to their defaults. Returns 0, or -1 if the
 * generated math was built for another real type than this file. */
int sewt_pwm_map_initialize(sewt_pwm_map_t *m);
/* One step of Ts = 0.001 s: outputs from (state, inputs, parameters), then the new state. */
void sewt_pwm_map_step(sewt_pwm_map_t *m, const sewt_pwm_map_in_t *in, sewt_pwm_map_out_t *out);
/* State back to its initial value; the instance may be initialized again. */
void sewt_pwm_map_terminate(sewt_pwm_map_t *m);

#endif /* SEWT_PWM_MAP_H */
