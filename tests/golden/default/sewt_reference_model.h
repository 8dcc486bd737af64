/* generated from template block.h.j2 by sewt 0.1.0 — do not edit */
/*
 * sewt_reference_model: Reference model (paper §5.1): second order with rate feed-forward, as a saturated (paper §5.1 Fig. 8).
 * Definition: fdd7c864064efbd2d82c2209f7f7163b66b0d47f37e7c3515d91bbe6fdad83bb. CasADi step function sewt_reference_model_f: 53 operations.
 *
 * command filter that never demands more than the stick rate limit L.
 *
 * The paper's model, Φ̈_ref = ω0² (Φ_cmd − Φ_ref) + 2ζω0 (Φ̇_cmd − Φ̇_ref), is rewritten as a
 * first-order lag of the reference rate towards a demanded rate v:
 *
 *     v     = (ω0 / 2ζ) (Φ_cmd − Φ_ref) + Φ̇_cmd
 *     Φ̈_ref = clamp(2ζω0 (clamp(v, ±L) − Φ̇_ref), ±a_max)
 *
 * Unsaturated (|v| ≤ L, small accelerations) this is the paper's equation exactly. Its
 * transfer function from a pure rate command, (2ζω0 s + ω0²)/(s² + 2ζω0 s + ω0²), has a zero
 * that made p_ref overshoot a 15 °/s stick to 17.7 °/s (PITFALLS); the saturation of v bounds
 * p_ref at L (below it, a partial stick is still overshot as in the paper, 7.5 → 8.6 °/s):
 * with semi-implicit Euler,
 *
 *     Φ̇_ref,k+1 = Φ̇_ref,k + Ts Φ̈_ref = (1 − α) Φ̇_ref,k + α clamp(v, ±L),  0 ≤ α ≤ 2ζω0 Ts ≤ 0.2
 *
 * is a convex combination of two numbers inside ±L, so |Φ̇_ref| ≤ L at every step whatever the
 * inputs (the final clamp to ±L only removes rounding). p_ref is the commanded rate smoothed by
 * a lag of time constant 1/(2ζω0) (0.31 s by default), and the angle reference is its integral,
 * Φ_ref,k+1 = Φ_ref,k + Ts Φ̇_ref,k+1: consistent with it by construction. a_max bounds the
 * reference acceleration, hence the feed-forward moment, of a stick reversal. In attitude mode
 * (pilot_command.py) v is the attitude demand (ω0/2ζ)(Φ_target − Φ_ref), saturated the same way,
 * so the RCAH → attitude switch cannot make p_ref dip and rebound.
 *
 * Engagement: while ctrl_enable is 0 the reference tracks the aircraft, Φ_ref = Φ,
 * Φ̇_ref = clamp(p, ±L), and Φ̈_ref = 0. Saturations only: no transcendental function.
 */
#ifndef SEWT_REFERENCE_MODEL_H
#define SEWT_REFERENCE_MODEL_H

#include "sewt_types.h"
#include "sewt_reference_model_casadi.h"

#define SEWT_REFERENCE_MODEL_N_IN 5
#define SEWT_REFERENCE_MODEL_N_OUT 3
#define SEWT_REFERENCE_MODEL_N_STATE 2
#define SEWT_REFERENCE_MODEL_N_PARAM 4

/* Inputs. */
typedef struct {
    sewt_real_t phi_cmd_rad; /* [rad] commanded roll angle */
    sewt_real_t phi_dot_cmd_rad_s; /* [rad/s] commanded roll rate (feed-forward) */
    sewt_real_t phi_rad; /* [rad] roll angle (aircraft simulation), tracked while not engaged */
    sewt_real_t p_rad_s; /* [rad/s] roll rate (aircraft simulation), tracked while not engaged */
    sewt_real_t ctrl_enable; /* [1] controller engaged (0/1) */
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
    sewt_real_t stick_rate_limit_rad_s; /* [rad/s] default 0.26179938779914941, range [0.001, 1.6000000000000001] */
    sewt_real_t ref_accel_limit_rad_s2; /* [rad/s^2] default 0.52359877559829882, range [0.001, 20.0] */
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
    casadi_real u_vec[5];
    casadi_real x_vec[2];
    casadi_real p_vec[4];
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
