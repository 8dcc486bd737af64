/* generated from template block.c.j2 by sewt 0.1.0 — do not edit */
/* sewt_error_controller: glue between named structs and the CasADi step function sewt_error_controller_f. */
#include "sewt_error_controller.h"

const sewt_error_controller_state_t sewt_error_controller_initial_state = {
    0.0, /* integrator_rad_s2 */
    0.0, /* rate_error_prev_rad_s */
    0.0, /* phi_id_rad */
    0.0, /* p_id_rad_s */
};

const sewt_error_controller_params_t sewt_error_controller_default_params = {
    2.625, /* k_rate_1_s */
    2.296875, /* k_angle_1_s2 */
    0.669921875, /* k_int_1_s3 */
    2.0, /* integrator_limit_rad_s2 */
    40.0, /* ideal_omega_rad_s */
    0.69999999999999996, /* ideal_zeta */
};

int sewt_error_controller_initialize(sewt_error_controller_t *m)
{
    m->x = sewt_error_controller_initial_state;
    m->p = sewt_error_controller_default_params;
    /* The math file says which real type it was compiled with; a mismatch would be a
     * silently different build, so refuse it. */
    return sewt_error_controller_casadi_casadi_real_size() == (int)sizeof(sewt_real_t) ? 0 : -1;
}

/* Field-by-field copies: portable C99, no assumption about struct padding. */
static void sewt_error_controller_pack(const sewt_error_controller_t *m, const sewt_error_controller_in_t *in, casadi_real *u, casadi_real *x, casadi_real *p)
{
    u[0] = in->phi_ref_rad;
    u[1] = in->phi_dot_ref_rad_s;
    u[2] = in->phi_ddot_ref_rad_s2;
    u[3] = in->phi_rad;
    u[4] = in->p_rad_s;
    u[5] = in->ctrl_enable;
    x[0] = m->x.integrator_rad_s2;
    x[1] = m->x.rate_error_prev_rad_s;
    x[2] = m->x.phi_id_rad;
    x[3] = m->x.p_id_rad_s;
    p[0] = m->p.k_rate_1_s;
    p[1] = m->p.k_angle_1_s2;
    p[2] = m->p.k_int_1_s3;
    p[3] = m->p.integrator_limit_rad_s2;
    p[4] = m->p.ideal_omega_rad_s;
    p[5] = m->p.ideal_zeta;
}

static void sewt_error_controller_unpack(sewt_error_controller_t *m, const casadi_real *x_next, const casadi_real *y, sewt_error_controller_out_t *out)
{
    m->x.integrator_rad_s2 = x_next[0];
    m->x.rate_error_prev_rad_s = x_next[1];
    m->x.phi_id_rad = x_next[2];
    m->x.p_id_rad_s = x_next[3];
    out->pdot_cmd_ac_rad_s2 = y[0];
    out->correction_rad_s2 = y[1];
}

void sewt_error_controller_step(sewt_error_controller_t *m, const sewt_error_controller_in_t *in, sewt_error_controller_out_t *out)
{
    sewt_error_controller_pack(m, in, m->u_vec, m->x_vec, m->p_vec);
    m->arg[0] = m->x_vec;
    m->arg[1] = m->u_vec;
    m->arg[2] = m->p_vec;
    m->res[0] = m->x_next_vec;
    m->res[1] = m->y_vec;
    /* The generated function has no failure path (no solver, no allocation). */
    (void)sewt_error_controller_f(m->arg, m->res, m->iw, m->w, 0);
    sewt_error_controller_unpack(m, m->x_next_vec, m->y_vec, out);
}

void sewt_error_controller_terminate(sewt_error_controller_t *m)
{
    m->x = sewt_error_controller_initial_state;
}
