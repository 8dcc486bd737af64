/* generated from template block.c.j2 by sewt 0.1.0 — do not edit */
/* sewt_reference_model: glue between named structs and the CasADi step function sewt_reference_model_f. */
#include "sewt_reference_model.h"

const sewt_reference_model_state_t sewt_reference_model_initial_state = {
    0.0, /* phi_ref_rad */
    0.0, /* phi_dot_ref_rad_s */
};

const sewt_reference_model_params_t sewt_reference_model_default_params = {
    2.0, /* omega0_rad_s */
    0.80000000000000004, /* zeta */
    0.26179938779914941, /* stick_rate_limit_rad_s */
    0.52359877559829882, /* ref_accel_limit_rad_s2 */
};

int sewt_reference_model_initialize(sewt_reference_model_t *m)
{
    m->x = sewt_reference_model_initial_state;
    m->p = sewt_reference_model_default_params;
    /* The math file says which real type it was compiled with; a mismatch would be a
     * silently different build, so refuse it. */
    return sewt_reference_model_casadi_casadi_real_size() == (int)sizeof(sewt_real_t) ? 0 : -1;
}

/* Field-by-field copies: portable C99, no assumption about struct padding. */
static void sewt_reference_model_pack(const sewt_reference_model_t *m, const sewt_reference_model_in_t *in, casadi_real *u, casadi_real *x, casadi_real *p)
{
    u[0] = in->phi_cmd_rad;
    u[1] = in->phi_dot_cmd_rad_s;
    u[2] = in->phi_rad;
    u[3] = in->p_rad_s;
    u[4] = in->ctrl_enable;
    x[0] = m->x.phi_ref_rad;
    x[1] = m->x.phi_dot_ref_rad_s;
    p[0] = m->p.omega0_rad_s;
    p[1] = m->p.zeta;
    p[2] = m->p.stick_rate_limit_rad_s;
    p[3] = m->p.ref_accel_limit_rad_s2;
}

static void sewt_reference_model_unpack(sewt_reference_model_t *m, const casadi_real *x_next, const casadi_real *y, sewt_reference_model_out_t *out)
{
    m->x.phi_ref_rad = x_next[0];
    m->x.phi_dot_ref_rad_s = x_next[1];
    out->phi_ref_rad = y[0];
    out->phi_dot_ref_rad_s = y[1];
    out->phi_ddot_ref_rad_s2 = y[2];
}

void sewt_reference_model_step(sewt_reference_model_t *m, const sewt_reference_model_in_t *in, sewt_reference_model_out_t *out)
{
    sewt_reference_model_pack(m, in, m->u_vec, m->x_vec, m->p_vec);
    m->arg[0] = m->x_vec;
    m->arg[1] = m->u_vec;
    m->arg[2] = m->p_vec;
    m->res[0] = m->x_next_vec;
    m->res[1] = m->y_vec;
    /* The generated function has no failure path (no solver, no allocation). */
    (void)sewt_reference_model_f(m->arg, m->res, m->iw, m->w, 0);
    sewt_reference_model_unpack(m, m->x_next_vec, m->y_vec, out);
}

void sewt_reference_model_terminate(sewt_reference_model_t *m)
{
    m->x = sewt_reference_model_initial_state;
}
