/* generated from template block.h.j2 by sewt 0.1.0 — do not edit */
/*
 * sewt_roll_sim: Roll simulation (paper Eqs. 5–6): linearised roll dynamics of the whole aircraft. (paper Eqs. 5-6).
 * Definition: fdd7c864064efbd2d82c2209f7f7163b66b0d47f37e7c3515d91bbe6fdad83bb. CasADi step function sewt_roll_sim_f: 35 operations.
 *
 *
 *     ṗ = (J_zz · M_x + J_zx · M_z) / (J_xx J_zz − J_zx²),   M_x = M_x,AC + L_p · p + M_other
 *     Φ̇ = p
 *
 * M_x,AC (both wings) comes from the tunnel via the simulation interface; roll damping L_p
 * and the other components' moment are estimates of what the clamped wing cannot show. Integrated with
 * semi-implicit Euler at Ts: p_k+1 = p_k + Ts ṗ_k, then Φ_k+1 = Φ_k + Ts p_k+1. The outputs are
 * the state at the start of the step (what the controller sees) and ṗ_k.
 *
 * The simulated flight starts at engagement: while ctrl_enable is 0 (disarmed, controller off,
 * fault) the aircraft is parked wings level at rest (Φ = p = ṗ = 0). A balance that reads a
 * bias or a gust with the flaps neutral would otherwise roll the simulated aircraft away
 * (a 1 N·m bias gives p → 30 °/s), and the controller would engage on a runaway.
 */
#ifndef SEWT_ROLL_SIM_H
#define SEWT_ROLL_SIM_H

#include "sewt_types.h"
#include "sewt_roll_sim_casadi.h"

#define SEWT_ROLL_SIM_N_IN 3
#define SEWT_ROLL_SIM_N_OUT 3
#define SEWT_ROLL_SIM_N_STATE 2
#define SEWT_ROLL_SIM_N_PARAM 5

/* Inputs. */
typedef struct {
    sewt_real_t mx_ac_nm; /* [N*m] wing roll moment, aircraft scale */
    sewt_real_t mz_ac_nm; /* [N*m] yaw moment, aircraft scale (negligible in the paper's test) */
    sewt_real_t ctrl_enable; /* [1] controller engaged (0/1): the simulated flight runs */
} sewt_roll_sim_in_t;

/* Outputs. */
typedef struct {
    sewt_real_t phi_rad; /* [rad] roll angle */
    sewt_real_t p_rad_s; /* [rad/s] roll rate */
    sewt_real_t pdot_rad_s2; /* [rad/s^2] roll acceleration */
} sewt_roll_sim_out_t;

/* States, carried explicitly from one step to the next. */
typedef struct {
    sewt_real_t phi_rad; /* [rad] roll angle */
    sewt_real_t p_rad_s; /* [rad/s] roll rate */
} sewt_roll_sim_state_t;

/* Tunable parameters: default value and allowed range in each comment. */
typedef struct {
    sewt_real_t jxx_kgm2; /* [kg*m^2] default 12000000.0, range [1.0000000000000001e-09, 1000000000000.0] */
    sewt_real_t jzz_kgm2; /* [kg*m^2] default 20000000.0, range [1.0000000000000001e-09, 1000000000000.0] */
    sewt_real_t jzx_kgm2; /* [kg*m^2] default 0.0, range [-1000000000000.0, 1000000000000.0] */
    sewt_real_t roll_damping_nms_rad; /* [N*m*s/rad] default -1500000.0, range [-1000000000000.0, 0.0] */
    sewt_real_t m_other_nm; /* [N*m] default 0.0, range [-1000000000000.0, 1000000000000.0] */
} sewt_roll_sim_params_t;

/* One instance: state, parameters and the static work arrays of the CasADi function.
 * Nothing is allocated; the arrays are sized from CasADi's *_SZ_* macros. */
typedef struct {
    sewt_roll_sim_state_t x;
    sewt_roll_sim_params_t p;
    const casadi_real *arg[sewt_roll_sim_f_SZ_ARG];
    casadi_real *res[sewt_roll_sim_f_SZ_RES];
    casadi_int iw[sewt_roll_sim_f_SZ_IW > 0 ? sewt_roll_sim_f_SZ_IW : 1];
    casadi_real w[sewt_roll_sim_f_SZ_W > 0 ? sewt_roll_sim_f_SZ_W : 1];
    casadi_real u_vec[3];
    casadi_real x_vec[2];
    casadi_real p_vec[5];
    casadi_real x_next_vec[2];
    casadi_real y_vec[3];
} sewt_roll_sim_t;

extern const sewt_roll_sim_state_t sewt_roll_sim_initial_state;
extern const sewt_roll_sim_params_t sewt_roll_sim_default_params;

/* State to its initial value, parameters to their defaults. Returns 0, or -1 if the
 * generated math was built for another real type than this file. */
int sewt_roll_sim_initialize(sewt_roll_sim_t *m);
/* One step of Ts = 0.001 s: outputs from (state, inputs, parameters), then the new state. */
void sewt_roll_sim_step(sewt_roll_sim_t *m, const sewt_roll_sim_in_t *in, sewt_roll_sim_out_t *out);
/* State back to its initial value; the instance may be initialized again. */
void sewt_roll_sim_terminate(sewt_roll_sim_t *m);

#endif /* SEWT_ROLL_SIM_H */
