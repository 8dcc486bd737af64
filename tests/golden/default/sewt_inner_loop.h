/* generated from template block.h.j2 by sewt 0.1.0 — do not edit */
/*
 * sewt_inner_loop: Inner-loop integrated controller (paper §5.2): K = [K_r K_y] from a design file. (paper §5.2 Fig. 10).
 * Definition: fdd7c864064efbd2d82c2209f7f7163b66b0d47f37e7c3515d91bbe6fdad83bb. CasADi step function sewt_inner_loop_f: 458 operations.
 *
 *
 *     x_k+1 = A x_k + B u_k,   δ_raw = C x_k + D u_k,   u = c · [M_x,cmd, M_x, g · acc1..4]
 *
 * The command is then rate-limited against the previous output and saturated at ±flap_limit,
 * in that order, so the output never leaves the limit and never moves faster than the slew.
 * The target runtime applies the same limits once more, last, in hand-written C.
 *
 * Engagement (docs/control_law.md), independent of the design's matrices:
 * - while ctrl_enable is 0 the controller state is held at zero and the target is neutral,
 *   so the flaps slew back to zero and a later engagement starts from x = 0, δ = 0;
 * - after engagement every controller input is scaled by c = smoothstep(f_c), f_c rising from
 *   0 to 1 over `engage_fade_s`: the first engaged output is C·0 + D·(0·u) = 0, continuous
 *   with neutral, and the controller's state evolves with the inputs it is actually given
 *   (the inputs are faded, not the output, so nothing inside the controller winds up);
 * - the GLA accelerations (the design's `gla_inputs`) are scaled by g = smoothstep(f_g), f_g
 *   moving towards gla_enable (0/1) by Ts/`gla_fade_s` per step up, Ts/`gla_fade_out_s`
 *   down, and reset to 0 while not engaged: switching GLA on (or engaging with it on) fades
 *   it in, switching it off fades it out. smoothstep(f) = 3f² − 2f³, polynomial, bit-exact
 *   with any libm.
 *
 * Design: structured (order 13, sha256 6730765135be).
 */
#ifndef SEWT_INNER_LOOP_H
#define SEWT_INNER_LOOP_H

#include "sewt_types.h"
#include "sewt_inner_loop_casadi.h"

#define SEWT_INNER_LOOP_N_IN 8
#define SEWT_INNER_LOOP_N_OUT 4
#define SEWT_INNER_LOOP_N_STATE 19
#define SEWT_INNER_LOOP_N_PARAM 5

/* Inputs. */
typedef struct {
    sewt_real_t mx_cmd_wt_nm; /* [N*m] commanded roll moment, tunnel scale */
    sewt_real_t mx_wt_nm; /* [N*m] measured balance roll moment */
    sewt_real_t acc1_m_s2; /* [m/s^2] wing-tip acceleration 1 */
    sewt_real_t acc2_m_s2; /* [m/s^2] wing-tip acceleration 2 */
    sewt_real_t acc3_m_s2; /* [m/s^2] wing-tip acceleration 3 */
    sewt_real_t acc4_m_s2; /* [m/s^2] wing-tip acceleration 4 */
    sewt_real_t ctrl_enable; /* [1] controller enable (0/1) */
    sewt_real_t gla_enable; /* [1] GLA feedback path enable (0/1) */
} sewt_inner_loop_in_t;

/* Outputs. */
typedef struct {
    sewt_real_t flap1_cmd_rad; /* [rad] flap 1 command, limited */
    sewt_real_t flap2_cmd_rad; /* [rad] flap 2 command, limited */
    sewt_real_t flap3_cmd_rad; /* [rad] flap 3 command, limited */
    sewt_real_t flap4_cmd_rad; /* [rad] flap 4 command, limited */
} sewt_inner_loop_out_t;

/* States, carried explicitly from one step to the next. */
typedef struct {
    sewt_real_t k0; /* [1] controller state */
    sewt_real_t k1; /* [1] controller state */
    sewt_real_t k2; /* [1] controller state */
    sewt_real_t k3; /* [1] controller state */
    sewt_real_t k4; /* [1] controller state */
    sewt_real_t k5; /* [1] controller state */
    sewt_real_t k6; /* [1] controller state */
    sewt_real_t k7; /* [1] controller state */
    sewt_real_t k8; /* [1] controller state */
    sewt_real_t k9; /* [1] controller state */
    sewt_real_t k10; /* [1] controller state */
    sewt_real_t k11; /* [1] controller state */
    sewt_real_t k12; /* [1] controller state */
    sewt_real_t flap1_prev_rad; /* [rad] previous flap command */
    sewt_real_t flap2_prev_rad; /* [rad] previous flap command */
    sewt_real_t flap3_prev_rad; /* [rad] previous flap command */
    sewt_real_t flap4_prev_rad; /* [rad] previous flap command */
    sewt_real_t ctrl_fade; /* [1] controller input fade-in since engagement, 0..1 */
    sewt_real_t gla_fade; /* [1] GLA feedback fade, 0..1 */
} sewt_inner_loop_state_t;

/* Tunable parameters: default value and allowed range in each comment. */
typedef struct {
    sewt_real_t flap_limit_rad; /* [rad] default 0.26179938779914941, range [0.0, 0.52359877559829882] */
    sewt_real_t flap_rate_limit_rad_s; /* [rad/s] default 8.7266462599716483, range [0.0, 87.266462599716476] */
    sewt_real_t engage_fade_s; /* [s] default 1.0, range [0.001, 10.0] */
    sewt_real_t gla_fade_s; /* [s] default 4.0, range [0.001, 10.0] */
    sewt_real_t gla_fade_out_s; /* [s] default 1.0, range [0.001, 10.0] */
} sewt_inner_loop_params_t;

/* One instance: state, parameters and the static work arrays of the CasADi function.
 * Nothing is allocated; the arrays are sized from CasADi's *_SZ_* macros. */
typedef struct {
    sewt_inner_loop_state_t x;
    sewt_inner_loop_params_t p;
    const casadi_real *arg[sewt_inner_loop_f_SZ_ARG];
    casadi_real *res[sewt_inner_loop_f_SZ_RES];
    casadi_int iw[sewt_inner_loop_f_SZ_IW > 0 ? sewt_inner_loop_f_SZ_IW : 1];
    casadi_real w[sewt_inner_loop_f_SZ_W > 0 ? sewt_inner_loop_f_SZ_W : 1];
    casadi_real u_vec[8];
    casadi_real x_vec[19];
    casadi_real p_vec[5];
    casadi_real x_next_vec[19];
    casadi_real y_vec[4];
} sewt_inner_loop_t;

extern const sewt_inner_loop_state_t sewt_inner_loop_initial_state;
extern const sewt_inner_loop_params_t sewt_inner_loop_default_params;

/* State to its initial value, parameters to their defaults. Returns 0, or -1 if the
 * generated math was built for another real type than this file. */
int sewt_inner_loop_initialize(sewt_inner_loop_t *m);
/* One step of Ts = 0.001 s: outputs from (state, inputs, parameters), then the new state. */
void sewt_inner_loop_step(sewt_inner_loop_t *m, const sewt_inner_loop_in_t *in, sewt_inner_loop_out_t *out);
/* State back to its initial value; the instance may be initialized again. */
void sewt_inner_loop_terminate(sewt_inner_loop_t *m);

#endif /* SEWT_INNER_LOOP_H */
