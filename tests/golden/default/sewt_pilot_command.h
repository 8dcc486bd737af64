/* generated from template block.h.j2 by sewt 0.1.0 — do not edit */
/*
 * sewt_pilot_command: Pilot command model (paper §5.1, Fig. 8): RCAH blended into attitude control. (paper §5.1 Fig. 8).
 * Definition: e62148f2dc2cabb556fe6b75cc68a1849c615d2a0611bc062422bee7b29580cd. CasADi step function sewt_pilot_command_f: 53 operations.
 *
 *
 * Within ±rcah_limit the stick roll rate (limited to ±stick_rate_limit) passes through and is
 * integrated into the commanded angle, so releasing the stick holds the attitude. Beyond it,
 * up to the hard ±bank_limit, the stick commands the angle directly — full stick is the bank
 * limit, a released stick the RCAH limit — and the rate path is zero. A weight w in [0, 1],
 * ramping over `blend_band` beyond the RCAH limit, makes the switch continuous in Φ.
 *
 * In attitude mode the commanded angle approaches its target through a first-order lag of
 * rate ω0 / (2ζ): the angle-per-rate gain 2ζ/ω0 of the reference model, so that the hand-over
 * has the reference model's own dynamics. The integrator is clamped to the hard limit.
 */
#ifndef SEWT_PILOT_COMMAND_H
#define SEWT_PILOT_COMMAND_H

#include "sewt_types.h"
#include "sewt_pilot_command_casadi.h"

#define SEWT_PILOT_COMMAND_N_IN 2
#define SEWT_PILOT_COMMAND_N_OUT 3
#define SEWT_PILOT_COMMAND_N_STATE 1
#define SEWT_PILOT_COMMAND_N_PARAM 6

/* Inputs. */
typedef struct {
    sewt_real_t stick_roll_rate_rad_s; /* [rad/s] pilot stick roll-rate command */
    sewt_real_t phi_rad; /* [rad] current roll angle from the roll simulation */
} sewt_pilot_command_in_t;

/* Outputs. */
typedef struct {
    sewt_real_t phi_cmd_rad; /* [rad] pilot-commanded roll angle */
    sewt_real_t phi_dot_cmd_rad_s; /* [rad/s] pilot-commanded roll rate */
    sewt_real_t attitude_weight; /* [1] 0 = RCAH, 1 = attitude control */
} sewt_pilot_command_out_t;

/* States, carried explicitly from one step to the next. */
typedef struct {
    sewt_real_t phi_cmd_int_rad; /* [rad] integrated commanded roll angle */
} sewt_pilot_command_state_t;

/* Tunable parameters: default value and allowed range in each comment. */
typedef struct {
    sewt_real_t rcah_limit_rad; /* [rad] default 0.6108652381980153, range [0.0, 1.5] */
    sewt_real_t bank_limit_rad; /* [rad] default 1.0471975511965976, range [0.0, 1.5] */
    sewt_real_t stick_rate_limit_rad_s; /* [rad/s] default 0.26179938779914941, range [0.0, 1.6000000000000001] */
    sewt_real_t blend_band_rad; /* [rad] default 0.034906585039886591, range [0.0001, 0.20000000000000001] */
    sewt_real_t omega0_rad_s; /* [rad/s] default 2.0, range [0.001, 50.0] */
    sewt_real_t zeta; /* [1] default 0.80000000000000004, range [0.001, 2.0] */
} sewt_pilot_command_params_t;

/* One instance: state, parameters and the static work arrays of the CasADi function.
 * Nothing is allocated; the arrays are sized from CasADi's *_SZ_* macros. */
typedef struct {
    sewt_pilot_command_state_t x;
    sewt_pilot_command_params_t p;
    const casadi_real *arg[sewt_pilot_command_f_SZ_ARG];
    casadi_real *res[sewt_pilot_command_f_SZ_RES];
    casadi_int iw[sewt_pilot_command_f_SZ_IW > 0 ? sewt_pilot_command_f_SZ_IW : 1];
    casadi_real w[sewt_pilot_command_f_SZ_W > 0 ? sewt_pilot_command_f_SZ_W : 1];
    casadi_real u_vec[2];
    casadi_real x_vec[1];
    casadi_real p_vec[6];
    casadi_real x_next_vec[1];
    casadi_real y_vec[3];
} sewt_pilot_command_t;

extern const sewt_pilot_command_state_t sewt_pilot_command_initial_state;
extern const sewt_pilot_command_params_t sewt_pilot_command_default_params;

/* State to its initial value, parameters to their defaults. Returns 0, or -1 if the
 * generated math was built for another real type than this file. */
int sewt_pilot_command_initialize(sewt_pilot_command_t *m);
/* One step of Ts = 0.001 s: outputs from (state, inputs, parameters), then the new state. */
void sewt_pilot_command_step(sewt_pilot_command_t *m, const sewt_pilot_command_in_t *in, sewt_pilot_command_out_t *out);
/* State back to its initial value; the instance may be initialized again. */
void sewt_pilot_command_terminate(sewt_pilot_command_t *m);

#endif /* SEWT_PILOT_COMMAND_H */
