/* generated from template block.c.j2 by sewt 0.1.0 — do not edit */
/* sewt_roll_sim: glue between named structs and the CasADi step function sewt_roll_sim_f. */
#include "sewt_roll_sim.h"

const sewt_roll_sim_state_t sewt_roll_sim_initial_state = {
    0.0, /* phi_rad */
    0.0, /* p_rad_s */
};

const sewt_roll_sim_params_t sewt_roll_sim_default_params = {
    12000000.0, /* jxx_kgm2 */
    20000000.0, /* jzz_kgm2 */
    0.0, /* jzx_kgm2 */
    -1500000.0, /* roll_damping_nms_rad */
    0.0, /* m_other_nm */
};

int sewt_roll_sim_initialize(sewt_roll_sim_t *m)
{
    m->x = sewt_roll_sim_initial_state;
    m->p = sewt_roll_sim_default_params;
    /* The math file says which real type it was compiled with; a mismatch would be a
     * silently different build, so refuse it. */
    return sewt_roll_sim_casadi_casadi_real_size() == (int)sizeof(sewt_real_t) ? 0 : -1;
}

/* Field-by-field copies: portable C99, no assumption about struct padding. */
static void sewt_roll_sim_pack(const sewt_roll_sim_t *m, const sewt_roll_sim_in_t *in, casadi_real *u, casadi_real *x, casadi_real *p)
{
    u[0] = in->mx_ac_nm;
    u[1] = in->mz_ac_nm;
    u[2] = in->ctrl_enable;
    x[0] = m->x.phi_rad;
    x[1] = m->x.p_rad_s;
    p[0] = m->p.jxx_kgm2;
    p[1] = m->p.jzz_kgm2;
    p[2] = m->p.jzx_kgm2;
    p[3] = m->p.roll_damping_nms_rad;
    p[4] = m->p.m_other_nm;
}

static void sewt_roll_sim_unpack(sewt_roll_sim_t *m, const casadi_real *x_next, const casadi_real *y, sewt_roll_sim_out_t *out)
{
    m->x.phi_rad = x_next[0];
    m->x.p_rad_s = x_next[1];
    out->phi_rad = y[0];
    out->p_rad_s = y[1];
    out->pdot_rad_s2 = y[2];
}

void sewt_roll_sim_step(sewt_roll_sim_t *m, const sewt_roll_sim_in_t *in, sewt_roll_sim_out_t *out)
{
    sewt_roll_sim_pack(m, in, m->u_vec, m->x_vec, m->p_vec);
    m->arg[0] = m->x_vec;
    m->arg[1] = m->u_vec;
    m->arg[2] = m->p_vec;
    m->res[0] = m->x_next_vec;
    m->res[1] = m->y_vec;
    /* The generated function has no failure path (no solver, no allocation). */
    (void)sewt_roll_sim_f(m->arg, m->res, m->iw, m->w, 0);
    sewt_roll_sim_unpack(m, m->x_next_vec, m->y_vec, out);
}

void sewt_roll_sim_terminate(sewt_roll_sim_t *m)
{
    m->x = sewt_roll_sim_initial_state;
}
