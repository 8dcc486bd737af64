/* generated from template block.h.j2 by sewt 0.1.0 — do not edit */
/*
 * sewt_pilot_command: Pilot command model (paper §5.1, Fig. 8): RCAH blended into attitude control. (paper §5.1 Fig. 8).
 * Definition: fdd7c864064efbd2d82c2209f7f7163b66b0d47f37e7c3515d91bbe6fdad83bb. CasADi step function sewt_pilot_command_f: 71 operations.
 *
 *
 * Within ±rcah_limit the stick roll rate s (limited to ±L = ±stick_rate_limit) passes through
 * and is integrated into the commanded angle Φ_int, so releasing the stick holds the attitude.
 * Beyond it, up to the hard ±bank_limit, the stick commands the angle directly — full stick is
 * the bank limit, a released stick the RCAH limit — and the rate path is zero. A weight
 * w = clamp((|Φ| − rcah) / blend_band, 0, 1) of the actual roll angle blends the two:
 *
 *     Φ_cmd = (1 − w) Φ_int + w Φ_target,   Φ̇_cmd = (1 − w) s,
 *     Φ_target = clamp(±rcah + (bank − rcah) s / L, ±bank)   (sign of Φ)
 *
 * w is continuous in Φ, so Φ_cmd and Φ̇_cmd are continuous in time. The reference model
 * (reference_model.py) forms its demanded rate (ω0/2ζ)(Φ_cmd − Φ_ref) + Φ̇_cmd, which is then
 * the same blend of the RCAH demand and the attitude demand (ω0/2ζ)(Φ_target − Φ_ref): the
 * attitude gain ω0/2ζ is the reference model's own, as the paper asks, and both demands are
 * saturated at ±L there. Where the integrator is not in charge (w > 0) it follows the actual
 * angle, Φ_int ← (1 − w)(Φ_int + Ts s) + w Φ, so that re-entering RCAH holds the angle the
 * aircraft is at instead of one the integrator ran ahead to.
 *
 * Engagement (docs/control_law.md): while ctrl_enable is 0 the integrator tracks the actual
 * angle (Φ_int = Φ) and the stick authority is zero; after engagement the stick fades in,
 * s = smoothstep(f) · clamp(stick, ±L) with f rising from 0 to 1 over `stick_fade_s`. No
 * transcendental function is used: the step is bit-exact with any libm.
 */
#ifndef SEWT_PILOT_COMMAND_H
#define SEWT_PILOT_COMMAND_H

#include "sewt_types.h"
#include "sewt_pilot_command_casadi.h"

#define SEWT_PILOT_COMMAND_N_IN 3
#define SEWT_PILOT_COMMAND_N_OUT 3
#define SEWT_PILOT_COMMAND_N_STATE 2
#define SEWT_PILOT_COMMAND_N_PARAM 5

/* Inputs. */
typedef struct {
    sewt_real_t stick_roll_rate_rad_s; /* [rad/s] pilot stick roll-rate command */
    sewt_real_t phi_rad; /* [rad] current roll angle from the roll simulation */
    sewt_real_t ctrl_enable; /* [1] controller engaged (0/1) */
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
    sewt_real_t stick_fade; /* [1] stick authority fade-in since engagement, 0..1 */
} sewt_pilot_command_state_t;

/* Tunable parameters: default value and allowed range in each comment. */
typedef struct {
    sewt_real_t rcah_limit_rad; /* [rad] default 0.6108652381980153, range [0.0, 1.5] */
    sewt_real_t bank_limit_rad; /* [rad] default 1.0471975511965976, range [0.0, 1.5] */
    sewt_real_t stick_rate_limit_rad_s; /* [rad/s] default 0.26179938779914941, range [0.001, 1.6000000000000001] */
    sewt_real_t blend_band_rad; /* [rad] default 0.034906585039886591, range [0.0001, 0.20000000000000001] */
    sewt_real_t stick_fade_s; /* [s] default 3.0, range [0.001, 10.0] */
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
    casadi_real u_vec[3];
    casadi_real x_vec[2];
    casadi_real p_vec[5];
    casadi_real x_next_vec[2];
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
